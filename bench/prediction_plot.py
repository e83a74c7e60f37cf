#!/usr/bin/env python3
"""Predicted against measured MSE from several runs, one scatter (Debian: python3-matplotlib).

  prediction_plot.py OUT.png LABEL=KIND:TABLE ...

KIND is `tradeoff` (bench/tradeoff.sh's table: texres render), `cycles`
(bench/cycles_check.sh's table: Blender Cycles, full render) or `cyclespass`
(the same table, full render + 1/4 of the diffuse-colour pass: what the point
profile's prediction stands for). Every row with a
prediction is a point (log-log, the [0.5, 2] band shaded); printed per run: how
many of the rows whose measured MSE is above 0.2 lie within [0.5, 2]."""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def rows(kind, path):
    for line in open(path):
        p = line.split()
        if len(p) < 9 or p[0] == "scene":
            continue
        try:
            if kind == "tradeoff":
                if p[2] == "default":
                    continue  # predicted for the point profile, not for texres render
                pred, meas = float(p[-4]), float(p[-1])
            else:  # cycles: scene camera config saved predicted full_lo full_hi full diff_lo diff_hi diffcol
                pred, meas = float(p[4]), float(p[7])
                if kind == "cyclespass":
                    meas += 0.25 * float(p[10])
        except ValueError:
            continue
        if pred == pred and pred > 0 and meas > 0:  # not NaN
            yield p[0].replace(".gltf", ""), pred, meas


fig, ax = plt.subplots(figsize=(6.5, 6.5))
markers = "os^Dv<>p"
for i, arg in enumerate(sys.argv[2:]):
    label, spec = arg.split("=", 1)
    kind, path = spec.split(":", 1)
    pts = list(rows(kind, path))
    above = [(p, m) for _, p, m in pts if m > 0.2]
    good = sum(1 for p, m in above if 0.5 <= m / p <= 2)
    print("%s: %d of %d configurations with measured MSE > 0.2 within [0.5, 2] (%d points in all)"
          % (label, good, len(above), len(pts)))
    ax.scatter([p for _, p, _ in pts], [m for _, _, m in pts], s=16, marker=markers[i % len(markers)],
               label="%s (%d/%d in band)" % (label, good, len(above)), alpha=0.8, zorder=3)
lo, hi = 1e-3, 1e2
ax.fill_between([lo, hi], [lo / 2, hi / 2], [lo * 2, hi * 2], color="0.9", zorder=0)  # under the points
ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
ax.axhline(0.2, color="0.5", lw=0.6, ls="--")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlim(lo, hi)
ax.set_ylim(lo, hi)
ax.set_xlabel("predicted MSE (8-bit, whole picture)")
ax.set_ylabel("measured MSE, converged")
ax.set_title("predicted against measured (band: within 2x; dashed: 0.2)")
ax.legend(fontsize=7, loc="upper left")
fig.tight_layout()
fig.savefig(sys.argv[1], dpi=110)
