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
  bsac_install_packages "${BSAC_CI_PACKAGES[@]}"
  # The sanitizer passes compile the kernels only for the instruction sets this CPU runs: a copy
  # it cannot run is compiled (and tested, where it runs) by the Release pass alone.
  isas=$(bsac_cpu_isas)
  sanitizer_flags=(-DBSAC_WERROR=ON -DBSAC_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=None
                   "-DCMAKE_CXX_FLAGS=-O1 -g1" "-DCMAKE_C_FLAGS=-O1 -g1")
  # -O1 with line tables only: the usual sanitizer setting, and the quickest to compile.
  echo "== sanitizer build (address, undefined; kernels for $isas)"
  bsac_build build-asan -DBSAC_SANITIZE=ON "-DBSAC_KERNEL_ISAS=$isas" "${sanitizer_flags[@]}"
  run_ctest build-asan -LE no_sanitizer || status=1

  echo "== fuzz build (clang, address, undefined, libFuzzer; portable kernels)"
  BSAC_BUILD_TARGETS="bsac ${BSAC_FUZZ_TARGETS[*]}" bsac_build build-fuzz \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DBSAC_SANITIZE=ON -DBSAC_FUZZ=ON \
    -DBSAC_KERNEL_ISAS=generic "${sanitizer_flags[@]}"
  # Each harness for 60 s from its committed seed corpus (tests/fuzz).
  run_ctest build-fuzz -L fuzz || status=1

  echo "== thread sanitizer build (the pool, the sharded learner, the split actor)"
  BSAC_BUILD_TARGETS="${BSAC_TSAN_TARGETS[*]}" bsac_build build-tsan -DBSAC_TSAN=ON \
    "-DBSAC_KERNEL_ISAS=$isas" "${sanitizer_flags[@]}"
  TSAN_OPTIONS="suppressions=$BSAC_ROOT/tests/tsan.supp halt_on_error=1 second_deadlock_stack=1" \
    run_ctest build-tsan -R "$BSAC_TSAN_TESTS" || status=1
fi

bsac_build build -DBSAC_WERROR=ON
run_ctest build || status=1
echo "== ctest summaries"
printf '%s\n' "${summaries[@]}"
exit $status
