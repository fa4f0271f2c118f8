#!/usr/bin/env bash
# Runs one libFuzzer harness for SECONDS from a copy of its seed corpus (the committed corpus
# is never written). Exits non-zero on a finding and names the input that shows it.
#   run_fuzzer.sh FUZZER SEED_CORPUS SECONDS WORK_DIR [extra libFuzzer flags...]
set -euo pipefail
fuzzer=$1 seeds=$2 seconds=$3 work=$4
shift 4
rm -rf "$work"
mkdir -p "$work/corpus" "$work/artifacts"
# Leaks and huge allocations are findings.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$(dirname "$0")/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
set +e
"$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -malloc_limit_mb=2048 \
  -print_final_stats=1 -artifact_prefix="$work/artifacts/" "$@" "$work/corpus" "$seeds" \
  2> "$work/log"
code=$?
set -e
grep -E '^(#[0-9]+.*(DONE|INITED)|stat::number_of_executed_units|stat::peak_rss_mb)' "$work/log" || true
if [ $code -ne 0 ]; then
  tail -n 60 "$work/log"
  echo "FINDING in $(basename "$fuzzer"): input(s) in $work/artifacts/:"
  ls -l "$work/artifacts/"
  echo "reproduce: $fuzzer $work/artifacts/<file>"
fi
exit $code
