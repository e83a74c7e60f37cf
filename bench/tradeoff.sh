#!/bin/sh
# Memory against quality over the shared scenes (bench/README.md): runs
# tradeoff_bench for every glTF scene (Showroom with both cameras) at one
# size and two sample counts, into OUT (a text table), then plots it.
#   bench/tradeoff.sh [BUILD] [SHARED] [OUT] [W] [H] [SPP_LO] [SPP_HI]
set -e
BUILD=${1:-build}; SHARED=${2:-../shared}; OUT=${3:-bench/tradeoff.txt}
W=${4:-320}; H=${5:-180}; LO=${6:-32}; HI=${7:-128}
: > "$OUT"
for s in DamagedHelmet FlightHelmet512 GlassBrokenWindow GlassHurricaneCandleHolder GlassVaseFlowers SheenChair \
         StainedGlassLamp ToyCar; do
    f=$(ls "$SHARED/scenes/$s/glTF/"*.gltf | head -1)
    "$BUILD/bench/tradeoff_bench" "$f" "$W" "$H" "$LO" "$HI" 2>/dev/null | sed "1{/^scene/d}" >> "$OUT"
done
for cam in 0 1; do
    "$BUILD/bench/tradeoff_bench" "$SHARED/scenes/Showroom/Showroom.gltf" "$W" "$H" "$LO" "$HI" $cam 2>/dev/null |
        sed "1{/^scene/d}" >> "$OUT"
done
PY=python3; [ -x /usr/bin/python3 ] && PY=/usr/bin/python3  # Debian's, with python3-matplotlib
"$PY" bench/tradeoff_plot.py "$OUT" "${OUT%.txt}"
"$PY" bench/prediction_plot.py "${OUT%.txt}_scatter.png" "texres render ${W}x$H=tradeoff:$OUT"
