#!/bin/sh
# Cross-check of the error model in Blender Cycles (bench/README.md): for each scene, the
# original against texres's bakes (default mipmap profile and --renderer point) and uniform
# caps, rendered by bench/quality_blender.py at W x H and two sample counts with the same seed;
# the converged MSE is extrapolated from MSE(N) = A + B/N, and set beside the predicted MSE of
# the point profile (Cycles point-samples its textures).
#   bench/cycles_check.sh [BUILD] [SHARED] [WORK] [W] [H] [SPP_LO] [SPP_HI] [SCENE...]
set -e
BUILD=$(cd "${1:-build}" && pwd); SHARED=$(cd "${2:-../shared}" && pwd); WORK=${3:-/tmp/texres-cycles}
W=${4:-320}; H=${5:-180}; LO=${6:-128}; HI=${7:-512}
shift 7 2>/dev/null || shift $#
SCENES=${*:-"SheenChair DamagedHelmet"}
T=$BUILD/texres
PY=$(cd "$(dirname "$0")" && pwd)/quality_blender.py
J=python3; [ -x /usr/bin/python3 ] && J=/usr/bin/python3
mkdir -p "$WORK"
printf '%-14s %-10s %9s %10s %9s %9s %10s\n' scene config saved predicted "mse_$LO" "mse_$HI" converged
for s in $SCENES; do
    orig=$(ls "$SHARED/scenes/$s/glTF/"*.gltf | head -1)
    for cfg in mipmap point cap512 cap256; do
        case $cfg in
            mipmap) opt="" ;;
            point) opt="--renderer point" ;;
            cap*) opt="--mode cap --cap ${cfg#cap} --renderer point" ;;
        esac
        rm -rf "$WORK/$s-$cfg"
        # shellcheck disable=SC2086
        "$T" bake "$orig" -o "$WORK/$s-$cfg" --width "$W" --height "$H" $opt --quiet
    done
    # the view the estimate framed, for Blender
    set -- $($J -c "
import json; v = json.load(open('$WORK/$s-mipmap/report.json'))['view']; e = v['eye']; f = v['forward']
print(','.join(map(str, e)), ','.join(str(e[i] + f[i]) for i in range(3)), v['yfov_deg'])")
    E=$1; TG=$2; FOV=$3
    for spp in $LO $HI; do
        for cfg in orig mipmap point cap512 cap256; do
            if [ $cfg = orig ]; then f=$orig; else f=$(ls "$WORK/$s-$cfg/"*.gltf | head -1); fi
            [ -f "$WORK/$s-$cfg-$spp.png" ] && [ $cfg = orig ] && continue
            blender -b -P "$PY" -- "$f" "$WORK/$s-$cfg-$spp.png" "$W" "$H" "$spp" "$E" "$TG" "$FOV" >/dev/null 2>&1
        done
    done
    for cfg in mipmap point cap512 cap256; do
        "$T" compare "$WORK/$s-orig-$LO.png" "$WORK/$s-$cfg-$LO.png" --json "$WORK/cmp.json" >/dev/null
        m1=$($J -c "import json; print(json.load(open('$WORK/cmp.json'))['mse'])")
        "$T" compare "$WORK/$s-orig-$HI.png" "$WORK/$s-$cfg-$HI.png" --json "$WORK/cmp.json" >/dev/null
        m2=$($J -c "import json; print(json.load(open('$WORK/cmp.json'))['mse'])")
        $J -c "
import json
r = json.load(open('$WORK/$s-$cfg/report.json'))
m = r['memory']; q = r.get('quality', {})
lo, hi, a, b = $m1, $m2, $LO, $HI
conv = (b * hi - a * lo) / (b - a)
print('%-14s %-10s %8.1fx %10.3f %9.3f %9.3f %10.3f' % ('$s', '$cfg', m['original_bytes'] / m['chosen_bytes'],
      q.get('predicted_mse', float('nan')), lo, hi, conv))"
    done
done
