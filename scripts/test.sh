#!/usr/bin/env bash
# Builds and runs the whole test suite. TV_SANITIZE=1 builds with ASan+UBSan in build-asan/.
# usage: scripts/test.sh [-DOPTION=VALUE...]   (passed to scripts/setup.sh, e.g. -DTV_WERROR=ON)
set -euo pipefail
cd "$(dirname "$0")/.."
export TV_TEST_TOOLS=1
if [ "${TV_SANITIZE:-0}" = "1" ]; then
  BUILD_TYPE=Debug scripts/setup.sh build-asan -DTV_SANITIZE=ON -DTV_BENCH=OFF "$@"
  cd build-asan
else
  scripts/setup.sh build "$@"
  cd build
fi
ctest --output-on-failure -j"$(nproc)"
