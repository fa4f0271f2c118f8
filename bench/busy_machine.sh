#!/usr/bin/env bash
# The learner on a busy machine: update_bench's rows at 1 and 2 threads, on a quiet machine and
# while another process (in its own session, as another user's job would be) keeps one core
# busy, alternated ROUNDS times in one run. Prints a table per row and condition with the ratio
# 2 threads / 1 thread, which on a 2-core machine with one core taken should stay >= 1.
#   bench/busy_machine.sh BUILD_DIR [ROWS_REGEX] [ROUNDS]
# Pause other work first (SIGSTOP); unset OPENBLAS_CORETYPE/OPENBLAS_L2_SIZE for this command.
set -euo pipefail
build=$1
rows=${2:-'^Update(Adaptive)?/(sac|hopper-3p)/Hopper/batch:256/|^Update(Adaptive)?/(sac|walker2d-5p)/Walker2d/batch:256/'}
rounds=${3:-2}
bench="$build/bench/update_bench"
[ -x "$bench" ] || { echo "no $bench (build with -DBSAC_BUILD_BENCH=ON)" >&2; exit 2; }
out=$(mktemp -d)
busy=
trap 'rm -rf "$out"; if [ -n "$busy" ]; then kill "$busy" 2>/dev/null || true; fi' EXIT

run() {  # run <condition> <round>
  # JSON: the CSV reporter refuses rows whose counters differ (two-thread rows add the machine's).
  "$bench" --benchmark_filter="$rows" --benchmark_min_time=2 --benchmark_format=json \
    2>/dev/null > "$out/$1-$2.json"
}

for ((r = 0; r < rounds; r++)); do
  run quiet "$r"
  setsid bash -c 'while :; do :; done' &
  busy=$!
  sleep 1
  run busy "$r"
  kill "$busy"
  wait "$busy" 2>/dev/null || true
  busy=
done

/usr/bin/python3 - "$out" <<'PY'
import collections, glob, json, os, re, sys
rates = collections.defaultdict(list)  # (row, threads, condition) -> updates/s
for path in glob.glob(os.path.join(sys.argv[1], "*.json")):
    condition = os.path.basename(path).split("-")[0]
    for rec in json.load(open(path))["benchmarks"]:
        m = re.match(r"(.*)/threads:(\d+)", rec["name"])
        if m and rec.get("updates_per_s"):
            rates[(m.group(1), int(m.group(2)), condition)].append(float(rec["updates_per_s"]))
print("| row | condition | 1 thread (updates/s) | 2 threads | 2 / 1 | adaptive, 2 threads | adaptive / best |")
print("|---|---|---|---|---|---|---|")
mean = lambda v: sum(v) / len(v)
span = lambda v: f"{mean(v):.1f} ({min(v):.1f}-{max(v):.1f})"
for row in sorted({k[0] for k in rates if k[0].startswith("Update/")}):
    for condition in ("quiet", "busy"):
        one, two = rates.get((row, 1, condition), []), rates.get((row, 2, condition), [])
        adaptive = rates.get((row.replace("Update/", "UpdateAdaptive/"), 2, condition), [])
        if one and two:
            m1, m2 = mean(one), mean(two)
            extra = (f" {span(adaptive)} | {mean(adaptive) / max(m1, m2):.2f} |" if adaptive
                     else " | |")
            print(f"| {row} | {condition} | {span(one)} | {span(two)} | {m2 / m1:.2f} |{extra}")
PY
