#!/bin/sh
# Memory with the default settings over the shared scenes (bench/README.md, "The goal with
# default settings"): texres estimate at W x H, geometric and default (content-aware), per scene
# and Showroom's two cameras, as a markdown table.
#   bench/memory_table.sh [BUILD] [SHARED] [W] [H]
set -e
BUILD=${1:-build}; SHARED=${2:-../shared}; W=${3:-1920}; H=${4:-1080}
T=$BUILD/texres
TMP=$(mktemp -d); trap 'rm -rf "$TMP"' EXIT
PY=python3; [ -x /usr/bin/python3 ] && PY=/usr/bin/python3
for s in DamagedHelmet FlightHelmet512 GlassBrokenWindow GlassHurricaneCandleHolder GlassVaseFlowers SheenChair \
         StainedGlassLamp ToyCar; do
    f=$(ls "$SHARED/scenes/$s/glTF/"*.gltf | head -1)
    "$T" estimate "$f" --width "$W" --height "$H" --json "$TMP/d-$s.json" >/dev/null 2>&1
    "$T" estimate "$f" --width "$W" --height "$H" --mode geometric --json "$TMP/g-$s.json" >/dev/null 2>&1
done
for c in 0 1; do
    "$T" estimate "$SHARED/scenes/Showroom/Showroom.gltf" --camera $c --width "$W" --height "$H" \
        --json "$TMP/d-Showroom camera $c.json" >/dev/null 2>&1
    "$T" estimate "$SHARED/scenes/Showroom/Showroom.gltf" --camera $c --width "$W" --height "$H" --mode geometric \
        --json "$TMP/g-Showroom camera $c.json" >/dev/null 2>&1
done
"$PY" - "$TMP" <<'PYEOF'
import glob, json, os, sys
tmp = sys.argv[1]
print("| scene | original MiB | geometric | default | predicted MSE |")
print("|---|---|---|---|---|")
o = c = 0
rows = sorted(glob.glob(os.path.join(tmp, "d-*.json")), key=lambda p: ("Showroom" in p, p))
for p in rows:
    name = os.path.basename(p)[2:-5]
    d = json.load(open(p)); g = json.load(open(os.path.join(tmp, "g-" + name + ".json")))
    dm, gm = d["memory"], g["memory"]
    if "Showroom" not in name:
        o += dm["original_bytes"]; c += dm["chosen_bytes"]
    print("| %s | %.1f | %.2f× | %.2f× | %.2f |" % (name, dm["original_bytes"] / 2**20,
          gm["original_bytes"] / gm["chosen_bytes"], dm["original_bytes"] / dm["chosen_bytes"],
          d["quality"]["predicted_mse"]))
    if name == "ToyCar":
        print("| single objects together | %.1f | | %.2f× | |" % (o / 2**20, o / c))
PYEOF
