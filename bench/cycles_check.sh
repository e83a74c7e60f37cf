#!/bin/sh
# Cross-check of the error model in Blender Cycles (bench/README.md): for each view, the
# original scene against texres's bakes and uniform caps, rendered by bench/quality_blender.py
# at W x H and two sample counts with the same seed (the full render and its diffuse-colour
# pass); each converged MSE is extrapolated from MSE(N) = A + B/N and set beside the bake's
# predicted MSE (report.json's quality.predicted_mse).
#   bench/cycles_check.sh [BUILD] [SHARED] [WORK] [W] [H] [SPP_LO] [SPP_HI] [VIEW...]
# VIEW: a scene folder of SHARED/scenes, or SCENE:CAMERA (default: every shared scene, Showroom
# with both cameras). CONFIGS (environment) lists the bakes, each one of:
#   default            texres bake with no option
#   mipmap | point     --renderer mipmap | point
#   tE                 --target-mse E (default profile)
#   fE                 --target-mse E --no-albedo-pass (the full render alone)
#   capN               --mode cap --cap N
#   bB                 --budget B (bytes, K/M/G suffixes)
#   gB                 --budget B --no-albedo-pass
# (default "default mipmap cap512 cap256"). Showroom under its sun converges more slowly than 1/N:
# judge it from 512 and 2048 spp (docs/estimate.md). KEEP=1 (environment): renders already in WORK are
# kept, not only the original's. One line per view and bake:
#   scene camera config saved predicted full_lo full_hi full diffcol_lo diffcol_hi diffcol
set -e
BUILD=$(cd "${1:-build}" && pwd); SHARED=$(cd "${2:-../shared}" && pwd); WORK=${3:-/tmp/texres-cycles}
W=${4:-320}; H=${5:-180}; LO=${6:-128}; HI=${7:-512}
shift 7 2>/dev/null || shift $#
VIEWS=${*:-"DamagedHelmet FlightHelmet512 GlassBrokenWindow GlassHurricaneCandleHolder GlassVaseFlowers SheenChair
            StainedGlassLamp ToyCar Showroom:0 Showroom:1"}
CONFIGS=${CONFIGS:-"default mipmap cap512 cap256"}
T=$BUILD/texres
. "$(dirname "$0")/cycles_common.sh"
mkdir -p "$WORK"

printf '%-26s %-6s %-10s %9s %9s %9s %9s %9s %9s %9s %9s\n' scene camera config saved predicted \
    "full_$LO" "full_$HI" full "diff_$LO" "diff_$HI" diffcol
for v in $VIEWS; do
    s=${v%%:*}; cam=; [ "$s" != "$v" ] && cam=${v#*:}
    orig=$(scene_file "$SHARED" "$s")
    tag=$s${cam:+-cam$cam}
    camopt=; [ -n "$cam" ] && camopt="--camera $cam"
    for cfg in $CONFIGS; do
        case $cfg in
            default) opt="" ;;
            mipmap|point) opt="--renderer $cfg" ;;
            t*) opt="--target-mse ${cfg#t}" ;;
            b*) opt="--budget ${cfg#b}" ;;
            g*) opt="--budget ${cfg#g} --no-albedo-pass" ;;
            f*) opt="--target-mse ${cfg#f} --no-albedo-pass" ;;
            cap*) opt="--mode cap --cap ${cfg#cap}" ;;
            *) echo "cycles_check: unknown config $cfg" >&2; exit 2 ;;
        esac
        rm -rf "$WORK/$tag-$cfg"
        # shellcheck disable=SC2086
        "$T" bake "$orig" -o "$WORK/$tag-$cfg" --width "$W" --height "$H" $camopt $opt --quiet >/dev/null
    done
    # the view the estimate used, for Blender
    first=$(echo $CONFIGS | cut -d' ' -f1)
    set -- $(report_view "$WORK/$tag-$first/report.json")
    E=$1; TG=$2; FOV=$3
    for spp in $LO $HI; do
        for cfg in orig $CONFIGS; do
            if [ $cfg = orig ]; then f=$orig; else f=$(ls "$WORK/$tag-$cfg/"*.gltf | head -1); fi
            out=$WORK/$tag-$cfg-$spp.png
            # the original's renders are kept; with KEEP=1 every render already there is (the bakes
            # are deterministic: copy an earlier run's PNGs into WORK to render only what is new)
            if [ $cfg = orig ] || [ -n "$KEEP" ]; then
                [ -f "$out" ] && [ -f "$WORK/$tag-$cfg-$spp-diffcol.png" ] && continue
            fi
            blender -b -P "$PY" -- "$f" "$out" "$W" "$H" "$spp" "$E" "$TG" "$FOV" >/dev/null 2>&1
        done
    done
    for cfg in $CONFIGS; do
        f1=$(mse "$WORK/$tag-orig-$LO.png" "$WORK/$tag-$cfg-$LO.png")
        f2=$(mse "$WORK/$tag-orig-$HI.png" "$WORK/$tag-$cfg-$HI.png")
        d1=$(mse "$WORK/$tag-orig-$LO-diffcol.png" "$WORK/$tag-$cfg-$LO-diffcol.png")
        d2=$(mse "$WORK/$tag-orig-$HI-diffcol.png" "$WORK/$tag-$cfg-$HI-diffcol.png")
        $J -c "
import json
r = json.load(open('$WORK/$tag-$cfg/report.json'))
m = r['memory']; q = r.get('quality', {})
a, b = $LO, $HI
conv = lambda lo, hi: (b * hi - a * lo) / (b - a)
print('%-26s %-6s %-10s %8.1fx %9.3f %9.3f %9.3f %9.3f %9.3f %9.3f %9.3f' % ('$s', '${cam:--}', '$cfg',
      m['original_bytes'] / m['chosen_bytes'], q.get('predicted_mse', float('nan')),
      $f1, $f2, conv($f1, $f2), $d1, $d2, conv($d1, $d2)))"
    done
done
