#!/usr/bin/env bash
# The test suite: install what is missing, build (warnings fatal), run every test with ctest.
# With CI=true the suite runs a second time under AddressSanitizer + UBSan.
set -euo pipefail
source "$(dirname "$0")/setup.sh"
bsac_install_packages

status=0
summaries=()
# Runs ctest in folder $1 (extra ctest arguments after it), keeping its summary line ("N% tests
# passed, ...") for the end: ctest prints lists of skipped or failed tests after it.
run_ctest() {
  local dir=$1 log
  shift
  log=$(mktemp)
  set +e
  (cd "$dir" && ctest --output-on-failure -j "$(nproc)" "$@") 2>&1 | tee "$log"
  local code=${PIPESTATUS[0]}
  set -e
  summaries+=("$dir: $(grep -E '^[0-9]+% tests passed' "$log" | tail -1)")
  rm -f "$log"
  return "$code"
}

if [ "${CI:-}" = "true" ]; then
  echo "== sanitizer build (address, undefined)"
  # -O1 with line tables only: the usual sanitizer setting, and the quickest to compile.
  bsac_build build-asan -DBSAC_SANITIZE=ON -DBSAC_WERROR=ON -DBSAC_BUILD_BENCH=OFF \
    -DCMAKE_BUILD_TYPE=None "-DCMAKE_CXX_FLAGS=-O1 -g1" "-DCMAKE_C_FLAGS=-O1 -g1"
  run_ctest build-asan -LE no_sanitizer || status=1
fi

bsac_build build -DBSAC_WERROR=ON
run_ctest build || status=1
echo "== ctest summaries"
printf '%s\n' "${summaries[@]}"
exit $status
