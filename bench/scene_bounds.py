#!/usr/bin/env python3
"""Prints a --lookat value for a second view of a glTF scene: 45 degrees to
the side of the front, a little above, at 0.6x the distance that frames the
scene's world bounds (node transforms applied to accessor min/max)."""
import json, math, sys

def mat_mul(a, b):
    return [sum(a[k * 4 + r] * b[c * 4 + k] for k in range(4)) for c in range(4) for r in range(4)]

def trs(n):
    if "matrix" in n:
        return n["matrix"]
    t = n.get("translation", [0, 0, 0]); q = n.get("rotation", [0, 0, 0, 1]); s = n.get("scale", [1, 1, 1])
    x, y, z, w = q
    r = [1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w),
         2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
         2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)]
    m = [r[0] * s[0], r[1] * s[0], r[2] * s[0], 0, r[3] * s[1], r[4] * s[1], r[5] * s[1], 0,
         r[6] * s[2], r[7] * s[2], r[8] * s[2], 0, t[0], t[1], t[2], 1]
    return m

g = json.load(open(sys.argv[1]))
lo = [math.inf] * 3; hi = [-math.inf] * 3
def visit(i, parent):
    n = g["nodes"][i]; m = mat_mul(parent, trs(n))
    if "mesh" in n:
        for p in g["meshes"][n["mesh"]]["primitives"]:
            a = g["accessors"][p["attributes"]["POSITION"]]
            for k in range(8):
                c = [a["max"][j] if k >> j & 1 else a["min"][j] for j in range(3)]
                w = [m[j] * c[0] + m[4 + j] * c[1] + m[8 + j] * c[2] + m[12 + j] for j in range(3)]
                for j in range(3):
                    lo[j] = min(lo[j], w[j]); hi[j] = max(hi[j], w[j])
    for c in n.get("children", []):
        visit(c, m)
ident = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
scene = g["scenes"][g.get("scene", 0)]
for r in scene["nodes"]:
    visit(r, ident)
c = [(lo[j] + hi[j]) / 2 for j in range(3)]
radius = 0.5 * math.sqrt(sum((hi[j] - lo[j]) ** 2 for j in range(3)))
dist = 0.6 * radius / math.tan(0.6911 / 2)
d = [math.sin(math.radians(45)), 0.35, math.cos(math.radians(45))]
l = math.sqrt(sum(x * x for x in d))
e = [c[j] + dist * d[j] / l for j in range(3)]
print(",".join("%.5g" % v for v in e + c))
