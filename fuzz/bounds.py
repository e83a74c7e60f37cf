#!/usr/bin/env python3
"""The hardening promise, measured (docs/hardening.md, "Bounds"): runs the CLI
on every input of the conformance set and of the fuzz corpora under
`ulimit -v` 4 GiB with a 10 s limit, and reports the worst wall time and the
highest peak RSS, each with its input, against the memory budget the runs
state (the --max-memory default: half of the 4 GiB address space).

    python3 fuzz/bounds.py TEXRES SHARED [CORPUS_DIR] [--jobs=N] [--wall=S] [--per-target=N]

Scenes (.gltf, .glb, .obj of SHARED/conformance and SHARED/scenes/obj; the
gltf, glb and obj corpora) run `estimate`, `bake` and `render`; images (the
image and bake corpora, the conformance set's images) run the three on a quad
textured with them; environment maps (the envmap corpus) run `render --env`.
Exits 1 when a run crashed (a signal), went over 10 s or over the budget.
On a loaded machine wall time says little: --wall=S kills a run only after S
seconds of wall time (default 10) and the 10 s limit is then held to its CPU
time (user + system, all threads), which is reported beside it."""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor

VMEM = 4 << 30
BUDGET = VMEM // 2
LIMIT_S = 10.0
VIEW = ["--width", "64", "--height", "36"]

QUAD = """{"asset":{"version":"2.0"},
"buffers":[{"byteLength":92,"uri":"data:application/octet-stream;base64,%s"}],
"bufferViews":[{"buffer":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":32},
{"buffer":0,"byteOffset":80,"byteLength":12}],
"accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,-1,-3],"max":[1,1,-3]},
{"bufferView":1,"componentType":5126,"count":4,"type":"VEC2"},
{"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}],
"images":[{"uri":"%s"}],"textures":[{"source":0}],
"materials":[{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0,"TEXCOORD_0":1},"indices":2,"material":0}]}],
"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}"""


def quad_bin():
    import base64
    import struct
    b = struct.pack("<12f", -1, -1, -3, 1, -1, -3, 1, 1, -3, -1, 1, -3)
    b += struct.pack("<8f", 0, 1, 1, 1, 1, 0, 0, 0)
    b += struct.pack("<6H", 0, 1, 2, 0, 2, 3)
    return base64.b64encode(b).decode()


def image_ext(data):
    if data.startswith(b"\x89PNG"):
        return ".png"
    if data.startswith(b"\xff\xd8"):
        return ".jpg"
    if data[:4] == b"RIFF" and data[8:12] == b"WEBP":
        return ".webp"
    if data.startswith(b"\x76\x2f\x31\x01"):
        return ".exr"
    if data.startswith(b"\xabKTX"):
        return ".ktx2"
    return ".png"


def limits():
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (VMEM, VMEM))


WALL_S = LIMIT_S
PER_TARGET = 0  # --per-target=N: an even sample of N inputs of each corpus (0: all)


def run(cmd, cwd):
    """(wall seconds, CPU seconds, peak RSS bytes, exit code or -signal, timed out)"""
    err = open(os.path.join(cwd, "stderr.txt"), "wb")
    env = dict(os.environ, CI="true")
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=err, preexec_fn=limits,
                         start_new_session=True, env=env)
    timed_out = False
    while True:
        pid, status, ru = os.wait4(p.pid, os.WNOHANG)
        if pid:
            break
        if time.monotonic() - t0 > WALL_S and not timed_out:
            timed_out = True
            os.killpg(p.pid, signal.SIGKILL)
        time.sleep(0.005)
    p.returncode = 0  # reaped by wait4
    err.close()
    secs = time.monotonic() - t0
    code = os.WEXITSTATUS(status) if os.WIFEXITED(status) else -os.WTERMSIG(status)
    return secs, ru.ru_utime + ru.ru_stime, ru.ru_maxrss * 1024, code, timed_out


def commands(texres, kind, path, work):
    """The runs for one input, as (label, argv) in folder work."""
    if kind == "scene":
        scene = path
    else:
        data = open(path, "rb").read()
        if kind == "image":
            name = "image" + image_ext(data)
            shutil.copyfile(path, os.path.join(work, name))
            scene = os.path.join(work, "quad.gltf")
            with open(scene, "w") as f:
                f.write(QUAD % (quad_bin(), name))
        else:  # envmap
            env = os.path.join(work, "env" + (".hdr" if data.startswith(b"#?") else ".exr"))
            shutil.copyfile(path, env)
            scene = os.path.join(work, "quad.gltf")
            with open(scene, "w") as f:
                f.write(QUAD % (quad_bin(), "none.png"))
            return [("render --env", [texres, "render", scene, "-o", "out.png", "--spp", "1", "--env", env] + VIEW)]
    return [
        ("estimate", [texres, "estimate", scene, "--quiet", "--no-cache", "--json", "out.json"] + VIEW),
        ("bake", [texres, "bake", scene, "-o", "baked", "--quiet", "--no-cache"] + VIEW),
        ("render", [texres, "render", scene, "-o", "out.png", "--spp", "1"] + VIEW),
    ]


def inputs(shared, corpus):
    out = []
    for root in [os.path.join(shared, "conformance"), os.path.join(shared, "scenes", "obj")]:
        for d, _, files in os.walk(root):
            for f in sorted(files):
                ext = os.path.splitext(f)[1].lower()
                if ext in (".gltf", ".glb", ".obj"):
                    out.append(("scene", os.path.join(d, f)))
                elif ext in (".png", ".jpg", ".jpeg", ".webp", ".exr", ".ktx2") and "conformance" in d:
                    out.append(("image", os.path.join(d, f)))
    if corpus:
        for target, kind in [("gltf", "scene"), ("glb", "scene"), ("obj", "scene"), ("image", "image"),
                             ("bake", "image"), ("envmap", "envmap")]:
            folder = os.path.join(corpus, target)
            if not os.path.isdir(folder):
                continue
            names = sorted(os.listdir(folder))
            if PER_TARGET and len(names) > PER_TARGET:  # an even sample
                names = names[::(len(names) + PER_TARGET - 1) // PER_TARGET]
            for f in names:
                p = os.path.join(folder, f)
                if kind == "scene" and target in ("gltf", "glb", "obj"):
                    # a corpus entry is bytes: named so the CLI reads it as its format
                    out.append(("corpus-" + target, p))
                else:
                    out.append((kind, p))
    return out


def main():
    global WALL_S, PER_TARGET
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    jobs = 2
    for a in sys.argv[1:]:
        if a.startswith("--jobs="):
            jobs = int(a.split("=")[1])
        if a.startswith("--wall="):
            WALL_S = float(a.split("=")[1])
        if a.startswith("--per-target="):
            PER_TARGET = int(a.split("=")[1])
    if len(args) < 2:
        print(__doc__)
        return 2
    texres, shared = os.path.abspath(args[0]), args[1]
    corpus = args[2] if len(args) > 2 else None
    todo = inputs(shared, corpus)
    lock = threading.Lock()
    worst_t = (0, None, None)
    worst_c = (0, None, None)
    worst_m = (0, None, None)
    bad = []
    counts = {}
    started = time.monotonic()

    def one(item):
        nonlocal worst_t, worst_c, worst_m
        kind, path = item
        work = tempfile.mkdtemp(prefix="texres-bounds-")
        try:
            if kind.startswith("corpus-"):
                ext = "." + kind.split("-")[1]
                p = os.path.join(work, "input" + ext)
                shutil.copyfile(path, p)
                kind, path = "scene", p
            for label, argv in commands(texres, kind, path, work):
                secs, cpu, rss, code, timed_out = run(argv, work)
                with lock:
                    counts[label] = counts.get(label, 0) + 1
                    if secs > worst_t[0]:
                        worst_t = (secs, label, item[1])
                    if cpu > worst_c[0]:
                        worst_c = (cpu, label, item[1])
                    if rss > worst_m[0]:
                        worst_m = (rss, label, item[1])
                    slow = timed_out or (secs > LIMIT_S if WALL_S <= LIMIT_S else cpu > LIMIT_S)
                    if slow or code < 0 or rss > BUDGET:
                        why = "over 10 s" if slow else "signal %d" % -code if code < 0 else "RSS over the budget"
                        bad.append("%s %s: %s" % (label, item[1], why))
                for leftover in ("out.json", "out.png", "baked"):
                    p = os.path.join(work, leftover)
                    if os.path.isdir(p):
                        shutil.rmtree(p)
                    elif os.path.exists(p):
                        os.remove(p)
        finally:
            shutil.rmtree(work, ignore_errors=True)

    with ThreadPoolExecutor(max_workers=jobs) as ex:
        list(ex.map(one, todo))
    total = sum(counts.values())
    print("bounds: %d inputs, %d runs (%s) in %.0f s, ulimit -v %d MiB, budget %d MiB" %
          (len(todo), total, ", ".join("%s %d" % kv for kv in sorted(counts.items())),
           time.monotonic() - started, VMEM >> 20, BUDGET >> 20))
    print("worst time: %.2f s wall (%s %s)" % worst_t)
    print("worst CPU:  %.2f s (%s %s)" % worst_c)
    print("peak RSS:   %.0f MiB (%s %s)" % (worst_m[0] / 2**20, worst_m[1], worst_m[2]))
    for b in bad:
        print("FAIL", b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
