#!/usr/bin/env python3
"""bench/cycles_check.sh's table as markdown, with the two checks of issue 9:
the default bake's converged MSE under 1.0 in the full render and the
diffuse-colour pass on every view, and measured/predicted within [0.5, 2]
wherever the measured MSE is above 0.2.
  cycles_table.py TABLE [TABLE...]   (a later row for the same view and bake wins)"""
import sys

rows = {}
for path in sys.argv[1:]:
    for line in open(path):
        p = line.split()
        if len(p) != 11 or p[0] == "scene":
            continue
        rows[(p[0], p[1], p[2])] = p
print("| scene | camera | bake | memory saved | predicted | full render | diffuse colour | measured / predicted |")
print("|---|---|---|---|---|---|---|---|")
for p in rows.values():
    pred, full, diff = float(p[4]), float(p[7]), float(p[10])
    print("| %s | %s | %s | %s | %.3f | %.3f | %.3f | %s |" % (p[0], p[1], p[2], p[3].replace("x", "×"), pred, full, diff,
                                                              "%.2f" % (full / pred) if pred > 0 else "-"))
print()
default = [p for p in rows.values() if p[2] == "default"]
worst = max(default, key=lambda p: max(float(p[7]), float(p[10])), default=None)
under = sum(1 for p in default if float(p[7]) < 1 and float(p[10]) < 1)
print("Default bake: %d of %d views under 1.0 in both the full render and the diffuse-colour pass%s." %
      (under, len(default), "; largest %s%s %.3f / %.3f" % (worst[0], "" if worst[1] == "-" else " cam " + worst[1],
                                                            float(worst[7]), float(worst[10])) if worst else ""))
above = [p for p in rows.values() if float(p[7]) > 0.2 and float(p[4]) > 0]
good = [p for p in above if 0.5 <= float(p[7]) / float(p[4]) <= 2]
print("Predicted against measured (full render): %d of %d bakes whose measured MSE is above 0.2 lie within [0.5, 2], "
      "on %d scenes (%s)." % (len(good), len(above), len({p[0] for p in good}),
                              ", ".join("%s %s %.2f" % (p[0], p[2], float(p[7]) / float(p[4])) for p in above)))
