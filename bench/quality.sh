#!/bin/sh
# bench/quality.sh SHARED TEXRES OUTDIR [WIDTH HEIGHT SPP]   (TEXEL_SCALES="0.5 2", FILTERS="anisotropic isotropic" by default)
# The paper's experiment (texres experiment) on every glTF scene in
# SHARED/scenes from two views, with the default estimate and with
# --filter isotropic, at WIDTHxHEIGHT and twice it; then, for the first view,
# the texel-per-pixel scale at which the MSE stays under 1.0. Writes
# OUTDIR/<scene>-<view>-<filter>/ (tables.md, experiment.json, pictures)
# and OUTDIR/summary.tsv. Heavy: run by hand, not under ctest.
set -eu
SHARED=${1:?usage: quality.sh SHARED TEXRES OUTDIR [W H SPP]}
TEXRES=${2:?}
OUT=${3:?}
W=${4:-640}
H=${5:-360}
SPP=${6:-16}
mkdir -p "$OUT"
SUMMARY="$OUT/summary.tsv"
printf 'scene\tview\tfilter\ttexel_scale\twidth\theight\toriginal_bytes\tchosen_bytes\tratio\tmse\tpsnr\tssim\n' >"$SUMMARY"

# Second view: 0.6x the framing distance, 45 degrees to the side, a little
# above, from the scene's world bounds (bench/scene_bounds.py).
HERE=$(dirname "$0")

summarize() { # dir scene view filter scale
    python3 - "$@" >>"$SUMMARY" <<'PY'
import json, sys
d, scene, view, filt, scale = sys.argv[1:6]
j = json.load(open(d + "/experiment.json"))
for r in j["runs"]:
    c = r["compare"]; m = r["memory"]
    print("\t".join(str(x) for x in [scene, view, filt, scale, r["width"], r["height"], m["original_bytes"],
                                      m["chosen_bytes"], "%.3f" % m["ratio"], "%.4f" % c["mse"],
                                      c["psnr"] if c["psnr"] is not None else "inf", "%.5f" % c["ssim"]]))
PY
}

for gltf in "$SHARED"/scenes/*/glTF/*.gltf; do
    scene=$(basename "$gltf" .gltf)
    cams=$(python3 -c "import json,sys; print(len(json.load(open(sys.argv[1])).get('cameras',[])))" "$gltf")
    if [ "$cams" -gt 1 ]; then
        views="cam0:--camera 0|cam4:--camera 4"
    else
        second=$(python3 "$HERE/scene_bounds.py" "$gltf")
        views="framed:|side:--lookat $second"
    fi
    IFS='|'
    for v in $views; do
        name=${v%%:*}
        args=${v#*:}
        for filt in ${FILTERS:-anisotropic isotropic}; do
            d="$OUT/$scene-$name-$filt"
            IFS=' '
            # shellcheck disable=SC2086
            "$TEXRES" experiment "$gltf" $args --filter $filt --width "$W" --height "$H" --spp "$SPP" -o "$d" \
                >"$d.log" 2>&1 || { echo "failed: $d (see $d.log)"; continue; }
            summarize "$d" "$scene" "$name" "$filt" 1
            tail -2 "$d.log"
            IFS='|'
        done
    done
    IFS=' '
    # texel scale at which the MSE stays under 1.0 (first view, default filter, W x H only)
    first=${views%%|*}
    args=${first#*:}
    for scale in ${TEXEL_SCALES:-0.5 2}; do
        d="$OUT/$scene-scale$scale"
        # shellcheck disable=SC2086
        "$TEXRES" experiment "$gltf" $args --texel-scale $scale --scales 1 --width "$W" --height "$H" --spp "$SPP" \
            -o "$d" >"$d.log" 2>&1 || { echo "failed: $d"; continue; }
        summarize "$d" "$scene" "${first%%:*}" anisotropic "$scale"
    done
done
echo "summary: $SUMMARY"
