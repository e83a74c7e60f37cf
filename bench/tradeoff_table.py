#!/usr/bin/env python3
"""bench/tradeoff.sh's table as markdown: per scene and view, memory saved
and converged MSE for texres's targets, the geometric rule and the uniform
caps, whether texres beats the best cap at no higher MSE, and each cap
against texres at the cap's own saving (a target saving at least as much at
no higher MSE, or texres's MSE read between its two nearest targets).
  tradeoff_table.py TABLE"""
import math
import sys
from collections import defaultdict

by = defaultdict(list)
for line in open(sys.argv[1]):
    p = line.split()
    if len(p) < 9 or p[0] == "scene" or p[0].startswith("#"):
        continue
    key = p[0].replace(".gltf", "") + ("" if p[1] == "-" else " cam " + p[1])
    by[key].append((" ".join(p[2:-6]), float(p[-5]), p[-4], float(p[-1])))
# the configurations the table holds: the default, the targets by value,
# the geometric rule, the caps from the largest
labels = {r[0] for rs in by.values() for r in rs}
cols = ([c for c in ["default"] if c in labels] +
        sorted((c for c in labels if c.startswith("target")), key=lambda c: float(c.split()[1])) +
        [c for c in ["geometric"] if c in labels] +
        sorted((c for c in labels if c.startswith("cap")), key=lambda c: -int(c.split()[1])))
print("| scene | " + " | ".join(cols) + " |")
print("|---|" + "---|" * len(cols))
for k, rs in by.items():
    d = {r[0]: r for r in rs}
    cells = []
    for c in cols:
        if c in d:
            _, ratio, pred, conv = d[c]
            cells.append("%.1f× / %.3f%s" % (ratio, conv, "" if pred == "nan" else " (%.3f)" % float(pred)))
        else:
            cells.append("-")
    print("| %s | %s |" % (k, " | ".join(cells)))
print()
print("| scene | texres default (target 0.25): saved / MSE | best cap with MSE ≤ that: saved / MSE | texres saves more? |")
print("|---|---|---|---|")
for k, rs in by.items():
    d = {r[0]: r for r in rs}
    t = d.get("target 0.25")
    if not t:
        continue
    caps = [r for r in rs if r[0].startswith("cap") and r[3] <= t[3] + 1e-9]
    best = max(caps, key=lambda r: r[1]) if caps else None
    print("| %s | %.1f× / %.3f | %s | %s |" % (k, t[1], t[3], "%s: %.1f× / %.3f" % (best[0], best[1], best[3]) if best else "none",
                                             "yes" if not best or t[1] >= best[1] else "no"))
print()

def at_saving(ts, ratio):
    """texres's MSE at a saving, read between its two nearest targets
    (log MSE linear in log saving); None outside them."""
    ts = sorted(ts, key=lambda r: r[1])
    for a, b in zip(ts, ts[1:]):
        if a[1] <= ratio <= b[1] and b[1] > a[1]:
            la, lb = math.log(max(a[3], 1e-4)), math.log(max(b[3], 1e-4))
            f = math.log(ratio / a[1]) / math.log(b[1] / a[1])
            return math.exp(la + f * (lb - la))
    return None


print("| scene | cap | cap: saved / MSE | texres at that saving | beaten? |")
print("|---|---|---|---|---|")
for k, rs in by.items():
    ts = [r for r in rs if r[0].startswith("target")]
    for c in (r for r in rs if r[0].startswith("cap") and r[1] > 1.001):
        direct = [t for t in ts if t[1] >= c[1] and t[3] <= c[3] + 1e-9]
        m = at_saving(ts, c[1])
        if direct:
            t = min(direct, key=lambda t: t[1])
            cell, won = "%s: %.1f× at %.3f" % (t[0], t[1], t[3]), "yes"
        elif m is not None:
            cell, won = "about %.3f (between targets)" % m, "yes" if m <= c[3] else "no"
        elif ts and all(t[1] > c[1] for t in ts):
            # every target saves more: texres's least MSE is above the cap's
            t = min(ts, key=lambda t: t[3])
            cell, won = "least MSE %.3f (%s, %.1f×)" % (t[3], t[0], t[1]), "no"
        else:
            cell, won = "not measured", "-"
        print("| %s | %s | %.1f× / %.3f | %s | %s |" % (k, c[0], c[1], c[3], cell, won))
print()
pairs = [(float(r[2]), r[3]) for rs in by.values() for r in rs if r[2] != "nan" and r[3] > 0.2]
good = sum(1 for p, m in pairs if p > 0 and 0.5 <= m / p <= 2)
print("Predicted against measured: of the %d configurations whose measured MSE is above 0.2, %d lie within "
      "[0.5, 2] of the prediction (measured/predicted: %s)." % (len(pairs), good,
      ", ".join("%.2f" % (m / p if p > 0 else float("inf")) for p, m in sorted(pairs, key=lambda q: q[1]))))
