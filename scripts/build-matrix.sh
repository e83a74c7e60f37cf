#!/bin/sh
# Builds texres (library, CLI, tests, fuzz replays, benchmarks) at every CMake
# build type with gcc and with clang, warnings as errors, then once without
# the optional dependencies; stops at the first build that fails or warns.
# Usage: scripts/build-matrix.sh [OUTDIR] (default build-matrix); JOBS=N.
set -eu
out=${1:-build-matrix}
jobs=${JOBS:-$(nproc)}
src=$(cd "$(dirname "$0")/.." && pwd)
build() { # name, then cmake arguments
    name=$1; shift
    d="$out/$name"
    cmake -S "$src" -B "$d" -DTEXRES_WERROR=ON "$@" >"$d.log" 2>&1
    if ! cmake --build "$d" -j "$jobs" >>"$d.log" 2>&1 || grep -q 'warning:' "$d.log"; then
        grep -m 20 -E 'warning:|error:' "$d.log" >&2 || tail -20 "$d.log" >&2
        echo "texres: build-matrix: $name failed (log: $d.log)" >&2
        exit 1
    fi
    echo "$name: ok"
}
mkdir -p "$out"
for cc in gcc clang; do
    for bt in Debug Release RelWithDebInfo MinSizeRel; do
        CC=$cc build "$cc-$bt" -DCMAKE_BUILD_TYPE=$bt
    done
done
CC=gcc build gcc-Release-minimal -DCMAKE_BUILD_TYPE=Release -DTEXRES_WITH_ASSIMP=OFF -DTEXRES_WITH_OPENEXR=OFF
