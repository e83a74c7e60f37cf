#!/usr/bin/env python3
"""Writes OUT.gltf: the Showroom (or any glTF with a camera node) with a glTF
animation on its first camera's node, a walk through the room from camera0's
place past the objects to the far end (translation and rotation, LINEAR,
keys every second over 4 s). Image and buffer URIs are rewritten relative
to OUT's folder, so the input (../shared) is only read.

usage: showroom_flythrough.py SHOWROOM.gltf OUT.gltf"""
import base64, json, math, os, struct, sys

src, out = sys.argv[1], sys.argv[2]
g = json.load(open(src))
sdir, odir = os.path.dirname(os.path.abspath(src)), os.path.dirname(os.path.abspath(out))
for key in ("images", "buffers"):
    for e in g.get(key, []):
        u = e.get("uri")
        if u and not u.startswith("data:"):
            e["uri"] = os.path.relpath(os.path.join(sdir, u), odir).replace(os.sep, "/")

node = next(i for i, n in enumerate(g["nodes"]) if "camera" in n)

def quat(yaw, pitch):
    """Yaw about +Y, then pitch about the camera's x (degrees); x,y,z,w."""
    y, p = math.radians(yaw) / 2, math.radians(pitch) / 2
    qy = (0, math.sin(y), 0, math.cos(y))
    qp = (math.sin(p), 0, 0, math.cos(p))
    x1, y1, z1, w1 = qy
    x2, y2, z2, w2 = qp
    return (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)

# (time, position, yaw, pitch): in through the front, past the bottle and the
# helmet, round the chair and the car, to the sofa and the lamp at the back
keys = [(0, (0, 1.2, 4), 0, -6.7), (1, (1.5, 1.0, 1.5), 20, -10), (2, (0.5, 1.4, -1.0), 0, -15),
        (3, (-1.5, 1.2, -3.0), -40, -8), (4, (-0.5, 1.5, -4.8), -95, -10)]
times = b"".join(struct.pack("<f", k[0]) for k in keys)
trans = b"".join(struct.pack("<3f", *k[1]) for k in keys)
rots = b"".join(struct.pack("<4f", *quat(k[2], k[3])) for k in keys)
blob = times + trans + rots
bi = len(g["buffers"])
g["buffers"].append({"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()})
v0 = len(g["bufferViews"])
g["bufferViews"] += [{"buffer": bi, "byteOffset": 0, "byteLength": len(times)},
                     {"buffer": bi, "byteOffset": len(times), "byteLength": len(trans)},
                     {"buffer": bi, "byteOffset": len(times) + len(trans), "byteLength": len(rots)}]
a0 = len(g["accessors"])
n = len(keys)
g["accessors"] += [{"bufferView": v0, "componentType": 5126, "count": n, "type": "SCALAR",
                    "min": [keys[0][0]], "max": [keys[-1][0]]},
                   {"bufferView": v0 + 1, "componentType": 5126, "count": n, "type": "VEC3"},
                   {"bufferView": v0 + 2, "componentType": 5126, "count": n, "type": "VEC4"}]
g.setdefault("animations", []).append({
    "name": "flythrough",
    "samplers": [{"input": a0, "output": a0 + 1}, {"input": a0, "output": a0 + 2}],
    "channels": [{"sampler": 0, "target": {"node": node, "path": "translation"}},
                 {"sampler": 1, "target": {"node": node, "path": "rotation"}}]})
with open(out + ".tmp", "w") as f:
    json.dump(g, f)
os.replace(out + ".tmp", out)
