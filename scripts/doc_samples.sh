#!/bin/sh
# Writes the program's output into the docs: every block
#     <!-- sample:NAME -->
#     ...
#     <!-- /sample -->
# in README.md and docs/*.md is replaced by what sample NAME (below) prints,
# fenced, with the commands it ran. Samples run in a fresh temporary folder
# with an empty content-analysis cache, as a first run would.
# Usage: scripts/doc_samples.sh TEXRES_BINARY [--check]
#   --check: change nothing; exit 1 and show the difference when a block is
#   stale or a NAME is unknown (the test docs::samples).
set -eu
texres=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
check=${2:-}
src=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/texres-samples-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
export XDG_CACHE_HOME="$tmp/cache"

# sample NAME: its block's text on stdout
sample() {
    case $1 in
    estimate) # README.md: the built-in scene of `make demo`, estimated
        (cd "$tmp" && "$texres" demo-scene demo --procedural >/dev/null)
        echo '$ texres demo-scene demo --procedural >/dev/null'
        echo '$ texres estimate demo/demo.gltf'
        (cd "$tmp" && "$texres" estimate demo/demo.gltf)
        ;;
    synth-list) # docs/synth.md: every generator's parameters and defaults
        echo '$ texres synth --list'
        "$texres" synth --list
        ;;
    *)
        echo "texres: doc_samples: unknown sample '$1'" >&2
        return 1
        ;;
    esac
}

stale=0
for doc in "$src"/README.md "$src"/docs/*.md; do
    names=$(sed -n 's/^<!-- sample:\([a-z0-9-]*\) -->$/\1/p' "$doc")
    [ -n "$names" ] || continue
    for name in $names; do
        { echo '```'; sample "$name"; echo '```'; } >"$tmp/$name.txt"
    done
    # the file with each block's lines replaced by its sample's
    awk -v dir="$tmp" '
        /^<!-- sample:[a-z0-9-]+ -->$/ {
            print; name = $2; sub(/^sample:/, "", name)
            while ((getline line < (dir "/" name ".txt")) > 0) print line
            close(dir "/" name ".txt"); skip = 1; next
        }
        /^<!-- \/sample -->$/ { skip = 0 }
        !skip { print }' "$doc" >"$tmp/doc.md"
    rel=${doc#"$src"/}
    if cmp -s "$doc" "$tmp/doc.md"; then
        continue
    elif [ "$check" = --check ]; then
        echo "texres: doc_samples: $rel is stale (scripts/doc_samples.sh build/texres rewrites it):" >&2
        diff -u "$doc" "$tmp/doc.md" | sed 1,2d >&2 || true
        stale=1
    else
        cp "$tmp/doc.md" "$doc"
        echo "wrote $rel"
    fi
done
exit $stale
