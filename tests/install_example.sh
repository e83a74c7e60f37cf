#!/bin/sh
# install::example — installs the built tree into a temporary prefix (install
# only, nothing rebuilt), then builds examples/estimate.c against that
# prefix through pkg-config (shared, and static with --static) and through
# find_package(texres), and runs each build and the installed CLI.
# Usage: install_example.sh BUILD_DIR SOURCE_DIR CC "C_FLAGS"; reads TEXRES_SHARED.
set -eu
build=$1 src=$2 cc=$3 cflags=$4
tmp=$(mktemp -d "${TMPDIR:-/tmp}/texres-install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "install::example: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/install.log" || fail "cmake --install failed"
p=$tmp/prefix
[ -x "$p/bin/texres" ] || fail "no bin/texres"
[ -f "$p/include/texres/texres.h" ] || fail "no include/texres/texres.h"
pc=$(find "$p" -name texres.pc | head -1)
[ -n "$pc" ] || fail "no texres.pc"
libdir=$(dirname "$(dirname "$pc")")
[ -f "$libdir/libtexres.a" ] || fail "no libtexres.a in $libdir"
so=$(readlink "$libdir/libtexres.so") || fail "libtexres.so is not a link to the SONAME file"
case $so in libtexres.so.[0-9]*) ;; *) fail "libtexres.so -> $so";; esac
[ -f "$libdir/cmake/texres/texresConfig.cmake" ] && [ -f "$libdir/cmake/texres/texresConfigVersion.cmake" ] ||
    fail "no texresConfig.cmake / texresConfigVersion.cmake"

# a small textured scene (one 256x256 image, no camera: the bounds are framed)
scene=${TEXRES_SHARED:-$src/../shared}/conformance/samples/BoxTextured/glTF/BoxTextured.gltf
[ -f "$scene" ] || fail "$scene is missing (TEXRES_SHARED)"
# the installed CLI runs from the prefix, on the installed shared library
version=$("$p/bin/texres" --version) || fail "texres --version failed"
"$p/bin/texres" estimate "$scene" --mode geometric >/dev/null || fail "installed texres estimate failed"

check() { # name, program: the right version, one line per texture, exit 1 on a failed load
    out=$("$2" "$scene") || fail "$1: exit $? on $scene"
    echo "$out" | head -1 | grep -qx "texres [0-9]*\.[0-9]*\.[0-9]*" || fail "$1: first line '$(echo "$out" | head -1)'"
    [ "texres $(echo "$out" | head -1 | cut -d' ' -f2)" = "$version" ] || fail "$1: runtime version differs from the CLI's ($version)"
    n=$(echo "$out" | grep -c ' -> [0-9]*x[0-9]*$' || true)
    [ "$n" -ge 1 ] || fail "$1: no texture lines in: $out"
    if "$2" "$tmp/missing.gltf" 2>"$tmp/err"; then fail "$1: a missing scene exited 0"; fi
    grep -q "^texres: .*missing.gltf" "$tmp/err" || fail "$1: no error line for a missing scene"
    echo "$1: ok ($n textures)"
}

export PKG_CONFIG_PATH="$libdir/pkgconfig"
# shellcheck disable=SC2046,SC2086
$cc $cflags -o "$tmp/ex_pc" "$src/examples/estimate.c" $(pkg-config --cflags --libs texres) -Wl,-rpath,"$libdir" ||
    fail "pkg-config build failed"
check pkg-config "$tmp/ex_pc"
# shellcheck disable=SC2046,SC2086
$cc $cflags -o "$tmp/ex_static" "$src/examples/estimate.c" $(pkg-config --cflags texres) "$libdir/libtexres.a" \
    $(pkg-config --static --libs texres | sed 's/-ltexres//') || fail "pkg-config --static build failed"
check pkg-config-static "$tmp/ex_static"

CC=$cc cmake -S "$src/examples" -B "$tmp/ex" -DCMAKE_PREFIX_PATH="$p" -DCMAKE_C_FLAGS="$cflags" \
    -DCMAKE_BUILD_RPATH="$libdir" >"$tmp/ex.log" 2>&1 || { cat "$tmp/ex.log" >&2; fail "find_package configure failed"; }
cmake --build "$tmp/ex" >>"$tmp/ex.log" 2>&1 || { cat "$tmp/ex.log" >&2; fail "find_package build failed"; }
check find_package "$tmp/ex/estimate"
