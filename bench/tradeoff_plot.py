#!/usr/bin/env python3
"""Plots of bench/tradeoff.sh's table (Debian: python3-matplotlib).

  tradeoff_plot.py TABLE PREFIX  ->  PREFIX_curves.png

Per scene and view, memory saved against converged MSE, texres's targets
against uniform caps (the scatter of predicted against measured is
bench/prediction_plot.py's)."""
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = []
for line in open(sys.argv[1]):
    p = line.split()
    if len(p) < 9 or p[0] == "scene" or p[0].startswith("#"):
        continue
    # scene camera config... : the config label is one or two words
    scene, cam = p[0], p[1]
    label = " ".join(p[2:-6])
    b, ratio, pred, lo, hi, conv = p[-6:]
    rows.append((f"{scene} cam {cam}" if cam != "-" else scene, label, int(b), float(ratio),
                 float(pred) if pred != "nan" else None, float(conv)))

by = defaultdict(list)
for row in rows:
    by[row[0]].append(row)
n = len(by)
cols = 3
fig, axes = plt.subplots((n + cols - 1) // cols, cols, figsize=(12, 3.2 * ((n + cols - 1) // cols)), squeeze=False)
for ax, (s, rs) in zip(axes.flat, sorted(by.items())):
    t = sorted([(r[5], r[3]) for r in rs if r[1].startswith("target")])
    c = sorted([(r[5], r[3], r[1]) for r in rs if r[1].startswith("cap")])
    g = [(r[5], r[3]) for r in rs if r[1] == "geometric"]
    ax.plot([x for x, _ in t], [y for _, y in t], "o-", label="texres target")
    ax.plot([x for x, _, _ in c], [y for _, y, _ in c], "s--", label="uniform cap")
    for x, y, l in c:
        ax.annotate(l.split()[1], (x, y), fontsize=6)
    if g:
        ax.plot([g[0][0]], [g[0][1]], "k^", label="geometric")
    d = [(r[5], r[3]) for r in rs if r[1] == "default"]
    if d:
        ax.plot([d[0][0]], [d[0][1]], "r*", markersize=9, label="default (point profile)")
    ax.set_xscale("symlog", linthresh=0.01)
    ax.set_yscale("log")
    ax.set_title(s, fontsize=9)
    ax.set_xlabel("MSE (converged)", fontsize=8)
    ax.set_ylabel("memory saved (x)", fontsize=8)
    ax.legend(fontsize=6)
for ax in list(axes.flat)[n:]:
    ax.axis("off")
fig.tight_layout()
fig.savefig(sys.argv[2] + "_curves.png", dpi=100)
