#!/bin/sh
# Installs the Debian 12 packages texres builds and tests with (README.md, "Layout").
# Does nothing when they are all present; otherwise apt-get installs the
# missing ones (as root, or through sudo). libepoxy-dev, libegl-dev,
# libegl-mesa0 and libgl1-mesa-dri are the raster pre-pass's (headless EGL,
# llvmpipe where there is no GPU; docs/raster.md). With --fuzz, only what `make
# fuzz` adds: clang and its libFuzzer runtime.
set -eu
PKGS="build-essential cmake pkg-config libembree-dev libcjson-dev libassimp-dev
libpng-dev libjpeg-dev libstb-dev libopenexr-dev libwebp-dev libdraco-dev libmeshoptimizer-dev
libepoxy-dev libegl-dev libegl-mesa0 libgl1-mesa-dri"
FUZZ=0
[ "${1:-}" = "--fuzz" ] && FUZZ=1 && PKGS="clang libclang-rt-dev"
missing=""
for p in $PKGS; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
# node and npm run the Khronos glTF validator in the bake tests; a node that
# is already there (from any source) will do, so only a missing one is installed
if [ $FUZZ -eq 0 ]; then
    command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || missing="$missing nodejs npm"
fi
[ -z "$missing" ] && exit 0
echo "texres: installing Debian packages:$missing"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing
