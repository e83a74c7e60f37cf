#!/bin/sh
# report::schemas — the JSON every command writes (estimate --json, merge's
# report, a bake's report.json, experiment.json, compare --json), made by real runs on a small
# demo scene, validated against docs/schema/*.schema.json with ajv (npm
# ajv-cli, installed by `make deps`; a missing validator fails, never skips).
# A report of one kind against the schema of another must fail, so the
# schemas are shown to reject. Usage: report_schemas.sh TEXRES_CLI SOURCE_DIR
set -eu
cli=$1 src=$2
ajv=${TEXRES_AJV:-$src/build-tools/node_modules/.bin/ajv}
[ -x "$ajv" ] || { echo "report::schemas: no ajv at $ajv (make deps installs it)" >&2; exit 1; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/texres-schemas.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "report::schemas: $*" >&2; exit 1; }
s=$src/docs/schema
valid() { # schema, data, refs...
    schema=$1 data=$2; shift 2
    refs=""
    for r in "$@"; do refs="$refs -r $s/$r"; done
    # shellcheck disable=SC2086
    "$ajv" validate --spec=draft7 --strict=true --all-errors -s "$s/$schema" $refs -d "$data" >"$tmp/ajv.log" 2>&1
}
export CI=1
"$cli" demo-scene -o "$tmp/demo" --texture-size 64 >/dev/null || fail "demo-scene failed"
"$cli" estimate "$tmp/demo/demo.gltf" --width 320 --height 180 -q --json "$tmp/estimate.json" || fail "estimate failed"
"$cli" estimate "$tmp/demo/demo.gltf" --width 320 --height 180 -q --mode geometric --lookat 0,2,6,0,0,0 \
    --json "$tmp/estimate-geometric.json" || fail "estimate --mode geometric failed"
"$cli" estimate "$tmp/demo/demo.gltf" --width 320 --height 180 -q --lookat 0,2,6,0,0,0 \
    --json "$tmp/estimate-lookat.json" || fail "estimate --lookat failed"
"$cli" merge "$tmp/estimate.json" "$tmp/estimate-lookat.json" -o "$tmp/merged.json" --quiet || fail "merge failed"
"$cli" bake "$tmp/demo/demo.gltf" -o "$tmp/baked" --width 320 --height 180 -q >/dev/null || fail "bake failed"
"$cli" experiment "$tmp/demo/demo.gltf" -o "$tmp/exp" --width 64 --height 36 --spp 2 --scales 1,2 >/dev/null 2>&1 ||
    fail "experiment failed"
"$cli" compare "$tmp/exp/reference-64x36.png" "$tmp/exp/baked-64x36.png" --json "$tmp/compare.json" >/dev/null ||
    fail "compare failed"
"$cli" compare "$tmp/exp/reference-64x36.png" "$tmp/exp/reference-64x36.png" --json "$tmp/compare-same.json" >/dev/null ||
    fail "compare (identical) failed"

for pair in "estimate.schema.json $tmp/estimate.json" "estimate.schema.json $tmp/estimate-geometric.json" \
    "estimate.schema.json $tmp/merged.json" \
    "compare.schema.json $tmp/compare.json" "compare.schema.json $tmp/compare-same.json"; do
    # shellcheck disable=SC2086
    set -- $pair
    valid "$1" "$2" || { cat "$tmp/ajv.log" >&2; fail "$2 does not match $1"; }
done
valid bake.schema.json "$tmp/baked/report.json" estimate.schema.json ||
    { cat "$tmp/ajv.log" >&2; fail "report.json does not match bake.schema.json"; }
valid experiment.schema.json "$tmp/exp/experiment.json" compare.schema.json ||
    { cat "$tmp/ajv.log" >&2; fail "experiment.json does not match experiment.schema.json"; }
# the schemas reject: an estimate has no per-texture bake, a compare is not an estimate
if valid bake.schema.json "$tmp/estimate.json" estimate.schema.json; then fail "bake schema took an estimate report"; fi
if valid estimate.schema.json "$tmp/compare.json"; then fail "estimate schema took a compare result"; fi
# an undocumented field is refused (every field is in docs/report.md and the schema)
sed 's/"generator":/"undocumented": 1, "generator":/' "$tmp/estimate.json" >"$tmp/extra.json"
if valid estimate.schema.json "$tmp/extra.json"; then fail "estimate schema took an undocumented field"; fi
echo "report::schemas: 8 outputs valid"
