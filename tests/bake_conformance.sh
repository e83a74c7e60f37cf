#!/bin/sh
# Bakes every glTF model under SHARED/conformance and SHARED/scenes (two at a
# time), reads each bake back with `texres estimate`, then checks them all
# in one node process (tests/gltf_roundtrip.js: which models must read,
# which are refused and why, validator, JSON diff, accessor bytes, sizes).
#   sh tests/bake_conformance.sh CLI VALIDATOR_DIR SHARED WORKDIR [JOBS [STRIDE]]
# STRIDE N > 1 takes every Nth model only (sanitizer builds, where each run
# costs seconds).
set -eu
cli=$1 vdir=$2 shared=$3 work=$4 jobs=${5:-2} stride=${6:-1}
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work"
find "$shared/conformance" "$shared/scenes" \( -name '*.gltf' -o -name '*.glb' \) | LC_ALL=C sort |
    awk -v s="$stride" 'NR % s == 0' > "$work/models.txt"
[ -s "$work/models.txt" ] || { echo "no models under $shared"; exit 1; }
# one job: bake into WORK/<n>, the baked scene read back into WORK/<n>.back.json
cat > "$work/job.sh" <<'EOF'
#!/bin/sh
cli=$1 work=$2
n=${3%%	*} model=${3#*	}
o="$work/$n"
timeout 300 "$cli" bake "$model" -o "$o" --width 128 --height 128 --quiet >/dev/null 2>"$o.err"
rc=$?
if [ $rc -eq 0 ]; then
    scene=$(cd "$o" && ls | grep -E '\.(gltf|glb)$' | head -n 1)
    timeout 300 "$cli" estimate "$o/$scene" --width 64 --height 64 --json "$o.back.json" >/dev/null 2>"$o.back.err" ||
        echo "reading the bake back failed" >>"$o.back.err"
fi
echo "$rc" >"$o.rc"
EOF
awk '{ printf "%d\t%s\n", NR, $0 }' "$work/models.txt" > "$work/numbered.txt"
tr '\n' '\0' < "$work/numbered.txt" | xargs -0 -P "$jobs" -n 1 nice sh "$work/job.sh" "$cli" "$work" || true
exec node "$here/gltf_roundtrip.js" "$vdir" "$work"
