#!/bin/sh
# Seed corpora for `make fuzz`, one folder per target under OUT: the
# committed seeds (fuzz/seeds) plus inputs taken from SHARED (../shared):
# the self-contained glTF and GLB files of the scenes and conformance sets,
# the OBJ conversions (with their MTL appended after "#MTL", as fuzz_obj
# reads them), images and environment maps. Small files only, so the
# corpora stay a few MiB and are never committed.
#   fuzz/make-corpus.sh SHARED OUT
set -eu
shared=$1
out=$2
here=$(dirname "$0")
for t in gltf glb obj datauri image envmap bake; do
    mkdir -p "$out/$t"
    cp "$here/seeds/$t/"* "$out/$t/" 2>/dev/null || true
done
take() { # take TARGET MAXKB PATTERN...
    t=$1 kb=$2
    shift 2
    for p in "$@"; do
        find "$shared" -type f -iname "$p" -size -"$kb"k 2>/dev/null | sort | while read -r f; do
            n=$(printf '%s' "$f" | sed "s|^$shared/||; s|[/ ]|_|g")
            cp "$f" "$out/$t/$n"
        done
    done
}
[ -d "$shared" ] || { echo "make-corpus: no $shared; committed seeds only"; exit 0; }
# glTF: only files whose buffers are data URIs reach past the JSON when fuzzed alone
find "$shared" -type f -name '*.gltf' -size -512k | sort | while read -r f; do
    if grep -q '"uri" *: *"data:' "$f" || ! grep -q '"uri"' "$f"; then
        cp "$f" "$out/gltf/$(printf '%s' "$f" | sed "s|^$shared/||; s|[/ ]|_|g")"
    fi
done
take glb 1024 '*.glb'
take image 256 '*.png' '*.jpg' '*.jpeg' '*.webp' '*.ktx2' '*.exr'
take bake 64 '*.png' '*.jpg' '*.jpeg' '*.exr'
take envmap 600 '*.exr' '*.hdr'
for f in "$shared"/scenes/obj/*/*.obj; do
    [ -f "$f" ] || continue
    m="${f%.obj}.mtl"
    n=$(basename "$f")
    { head -c 200000 "$f"; printf '\n#MTL\n'; [ -f "$m" ] && cat "$m"; } >"$out/obj/$n"
done
# data URIs: the ones inside the glTF files
grep -ho '"data:[^"]*"' "$out/gltf/"* 2>/dev/null | head -c 2000000 | tr -d '"' | awk 'length($0) < 200000 { print > ("'"$out"'/datauri/uri-" NR ".txt") }' || true
for t in gltf glb obj datauri image envmap bake; do
    printf '%s: %s inputs\n' "$t" "$(ls "$out/$t" | wc -l)"
done
