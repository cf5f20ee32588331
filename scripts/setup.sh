#!/usr/bin/env bash
# Installs turingvertex's Debian packages when missing, then configures and builds.
# usage: [BUILD_TYPE=Release] [TARGETS="t1 t2"] scripts/setup.sh [BUILD_DIR] [-DOPTION=VALUE...]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${1:-build}
shift || true

PACKAGES=(build-essential cmake ninja-build pkg-config ccache
          libcgal-dev libeigen3-dev libmetis-dev libassimp-dev libosmesa6-dev libgtest-dev libgmock-dev libbenchmark-dev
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
BUILD_TYPE=${BUILD_TYPE:-Release}
# Configure when the build dir is new, or when BUILD_TYPE or a -DNAME=VALUE argument differs from
# the value cached in it (any other argument, e.g. -U or -Wno-dev, always reconfigures). An
# option not given keeps its cached value. CMake's output is shown when it fails.
cached() {  # the value of cache entry $1 in BUILD_DIR/CMakeCache.txt, empty when absent
  sed -n "s/^$1:[A-Za-z]*=//p" "$BUILD_DIR/CMakeCache.txt" 2>/dev/null | head -n 1
}
why=""
if [ ! -f "$BUILD_DIR/build.ninja" ] || [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  why="new build dir"
else
  [ "$(cached CMAKE_BUILD_TYPE)" = "$BUILD_TYPE" ] || why="CMAKE_BUILD_TYPE $(cached CMAKE_BUILD_TYPE) -> $BUILD_TYPE"
  for a in "$@"; do
    case "$a" in
      -D?*=*)
        name=${a#-D}
        value=${name#*=}
        name=${name%%=*}
        name=${name%%:*}  # -DNAME:TYPE=VALUE
        [ "$(cached "$name")" = "$value" ] || why="${why:+$why, }$name $(cached "$name") -> $value" ;;
      *) why="${why:+$why, }argument $a" ;;
    esac
  done
fi
if [ -n "$why" ]; then
  echo "setup.sh: configuring $BUILD_DIR ($why)" >&2
  mkdir -p "$BUILD_DIR"
  log="$BUILD_DIR/cmake-configure.log"
  if ! cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE" "$@" >"$log" 2>&1; then
    cat "$log" >&2
    echo "setup.sh: cmake failed configuring $BUILD_DIR (log above, also in $log)" >&2
    exit 1
  fi
fi
if [ -n "${TARGETS:-}" ]; then
  cmake --build "$BUILD_DIR" -j"$(nproc)" --target ${TARGETS}
else
  cmake --build "$BUILD_DIR" -j"$(nproc)"
fi
