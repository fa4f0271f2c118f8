#!/usr/bin/env bash
# The test suite: install what is missing, build (warnings fatal), run every test with ctest.
# With CI=true the suite runs a second time under AddressSanitizer + UBSan.
set -euo pipefail
source "$(dirname "$0")/setup.sh"
bsac_install_packages

status=0
if [ "${CI:-}" = "true" ]; then
  echo "== sanitizer build (address, undefined)"
  # -O1 with line tables only: the usual sanitizer setting, and the quickest to compile.
  bsac_build build-asan -DBSAC_SANITIZE=ON -DBSAC_WERROR=ON -DBSAC_BUILD_BENCH=OFF \
    -DCMAKE_BUILD_TYPE=None "-DCMAKE_CXX_FLAGS=-O1 -g1" "-DCMAKE_C_FLAGS=-O1 -g1"
  (cd build-asan && ctest --output-on-failure -j "$(nproc)" -LE no_sanitizer) || status=1
fi

bsac_build build -DBSAC_WERROR=ON
(cd build && ctest --output-on-failure -j "$(nproc)") || status=1
exit $status
