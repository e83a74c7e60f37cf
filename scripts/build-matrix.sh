#!/bin/sh
# Builds texres (library, CLI, tests, fuzz replays, benchmarks) at every CMake
# build type with gcc and with clang, warnings as errors, then without each
# optional dependency (assimp, OpenEXR, libwebp, the raster backend) and
# without all of them; stops at the first build that fails or warns.
# TESTS=1 also runs ctest in the builds without dependencies (the cases that
# need one are not registered there). ONLY=REGEX builds the names matching it.
# Usage: scripts/build-matrix.sh [OUTDIR] (default build-matrix); JOBS=N.
set -eu
out=${1:-build-matrix}
jobs=${JOBS:-$(nproc)}
src=$(cd "$(dirname "$0")/.." && pwd)
build() { # name, then cmake arguments
    name=$1; shift
    d="$out/$name"
    if [ -n "${ONLY:-}" ] && ! echo "$name" | grep -Eq "$ONLY"; then
        return 0
    fi
    cmake -S "$src" -B "$d" -DTEXRES_WERROR=ON "$@" >"$d.log" 2>&1
    if ! cmake --build "$d" -j "$jobs" >>"$d.log" 2>&1 || grep -q 'warning:' "$d.log"; then
        grep -m 20 -E 'warning:|error:' "$d.log" >&2 || tail -20 "$d.log" >&2
        echo "texres: build-matrix: $name failed (log: $d.log)" >&2
        exit 1
    fi
    case $name in
    *-no-*|*-minimal)
        if [ "${TESTS:-0}" = 1 ] && ! (cd "$d" && ctest -j "$jobs" >>"$name.test.log" 2>&1); then
            grep -E 'Failed|\*\*\*' "$d/$name.test.log" >&2 || tail -20 "$d/$name.test.log" >&2
            echo "texres: build-matrix: $name: tests failed (log: $d/$name.test.log)" >&2
            exit 1
        fi
        ;;
    esac
    echo "$name: ok"
}
mkdir -p "$out"
for cc in gcc clang; do
    for bt in Debug Release RelWithDebInfo MinSizeRel; do
        CC=$cc build "$cc-$bt" -DCMAKE_BUILD_TYPE=$bt
    done
done
R="-DCMAKE_BUILD_TYPE=Release"
CC=gcc build gcc-Release-no-assimp $R -DTEXRES_WITH_ASSIMP=OFF
CC=gcc build gcc-Release-no-openexr $R -DTEXRES_WITH_OPENEXR=OFF
CC=gcc build gcc-Release-no-webp $R -DTEXRES_WITH_WEBP=OFF
CC=gcc build gcc-Release-no-raster $R -DTEXRES_RASTER=OFF
CC=gcc build gcc-Release-minimal $R -DTEXRES_WITH_ASSIMP=OFF -DTEXRES_WITH_OPENEXR=OFF -DTEXRES_WITH_WEBP=OFF \
    -DTEXRES_RASTER=OFF
