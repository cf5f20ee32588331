#!/usr/bin/env bash
# Installs turingvertex's Debian packages when missing, then configures and builds.
# usage: scripts/setup.sh [BUILD_DIR] [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${1:-build}
shift || true

PACKAGES=(build-essential cmake ninja-build pkg-config ccache
          libcgal-dev libeigen3-dev libassimp-dev libosmesa6-dev libgtest-dev libgmock-dev libbenchmark-dev
          libtbb-dev libtomlplusplus-dev libcli11-dev libpng-dev libjpeg-dev libfreetype-dev zlib1g-dev fonts-dejavu-core
          ffmpeg python3-matplotlib
          python3-dev pybind11-dev python3-numpy python3-pandas python3-pil python3-pytest
          python3-nbclient python3-nbformat python3-ipykernel)
# The test suite's extra tools (scripts/test.sh sets TV_TEST_TOOLS=1): the cluster engines that
# the sweep tests run for real (Snakemake, a one-node SLURM with munge).
if [ "${TV_TEST_TOOLS:-0}" = "1" ]; then
  PACKAGES+=(snakemake slurm-wlm munge)
fi
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

export CCACHE_BASEDIR="$PWD"
if [ ! -f "$BUILD_DIR/build.ninja" ]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" "$@" >/dev/null
fi
if [ -n "${TARGETS:-}" ]; then
  cmake --build "$BUILD_DIR" -j"$(nproc)" --target ${TARGETS}
else
  cmake --build "$BUILD_DIR" -j"$(nproc)"
fi
