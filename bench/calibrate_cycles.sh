#!/bin/sh
# Sensitivity of a texture kind that texres render does not model, measured in Blender Cycles
# (docs/estimate.md, "Sensitivities"): texres bakes the scene with that kind's sensitivity at 1
# and every other kind's at 1000 but occlusion's (so only the kind's textures are cut) at each target E; the
# predicted MSE of the kind's textures in the bake's report is then their map error as the
# model weights it, and the converged
# Cycles MSE over it (full render, bench/quality_blender.py at two sample counts, same seed,
# MSE(N) = A + B/N) is the kind's sensitivity. The point profile (Cycles').
#   bench/calibrate_cycles.sh [BUILD] [SHARED] [WORK] [W] [H] [SPP_LO] [SPP_HI] SCENE[:CAMERA] KIND[,KIND] E...
# Kinds sharing a texture (StainedGlassLamp's transmission and clearcoat) are given together.
set -e
BUILD=$(cd "${1:-build}" && pwd); SHARED=$(cd "${2:-../shared}" && pwd); WORK=${3:-/tmp/texres-cycles}
W=${4:-320}; H=${5:-180}; LO=${6:-128}; HI=${7:-512}; VIEW=$8; KINDS=$9
shift 9
T=$BUILD/texres
. "$(dirname "$0")/cycles_common.sh"
# occlusion keeps its default, 0: Cycles leaves the map unconnected, so it may be cut freely
ALL="baseColor metallicRoughness normal emissive transmission thickness clearcoat clearcoatRoughness
     clearcoatNormal sheenColor sheenRoughness specular specularColor iridescence iridescenceThickness anisotropy
     diffuseTransmission diffuseTransmissionColor"
s=${VIEW%%:*}; cam=; [ "$s" != "$VIEW" ] && cam=${VIEW#*:}
orig=$(scene_file "$SHARED" "$s")
tag=$s${cam:+-cam$cam}
sens=
for k in $ALL; do
    case ",$KINDS," in *",$k,"*) sens="$sens --sensitivity $k=1" ;; *) sens="$sens --sensitivity $k=1000" ;; esac
done
mkdir -p "$WORK"
printf '%-26s %-22s %6s %9s %9s %9s %9s %11s\n' scene kinds target predicted "mse_$LO" "mse_$HI" converged sensitivity
for e in "$@"; do
    out=$WORK/$tag-cal-$(echo "$KINDS" | tr , -)-$e
    rm -rf "$out"
    # shellcheck disable=SC2086
    "$T" bake "$orig" -o "$out" --width "$W" --height "$H" ${cam:+--camera $cam} --renderer point --target-mse "$e" \
        $sens --quiet >/dev/null
    set -- $(report_view "$out/report.json")
    for spp in $LO $HI; do
        [ -f "$WORK/$tag-orig-$spp.png" ] ||
            blender -b -P "$PY" -- "$orig" "$WORK/$tag-orig-$spp.png" "$W" "$H" "$spp" "$1" "$2" "$3" >/dev/null 2>&1
        blender -b -P "$PY" -- "$(ls "$out/"*.gltf | head -1)" "$out-$spp.png" "$W" "$H" "$spp" "$1" "$2" "$3" \
            >/dev/null 2>&1
    done
    m1=$(mse "$WORK/$tag-orig-$LO.png" "$out-$LO.png")
    m2=$(mse "$WORK/$tag-orig-$HI.png" "$out-$HI.png")
    $J -c "
import json
kinds = set('$KINDS'.split(','))
# the kind's own textures: the others, held at sensitivity 1000, only lose what is flat in them
p = sum(t['predicted_mse'] or 0 for t in json.load(open('$out/report.json'))['textures'] if kinds & set(t['kinds']))
a, b, lo, hi = $LO, $HI, $m1, $m2
conv = (b * hi - a * lo) / (b - a)
print('%-26s %-22s %6s %9.3f %9.3f %9.3f %9.3f %11.3f' % ('$tag', '$KINDS', '$e', p, lo, hi, conv, conv / p if p > 0 else float('nan')))"
done
