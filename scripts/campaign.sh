#!/usr/bin/env bash
# Runs a list of `bsac train` runs, N at a time, each with one thread at nice 19, and continues
# them when run again: a finished run is skipped, an interrupted one resumes from its last
# checkpoint (`bsac resume`, exact with its replay dump). Stands in for `bsac sweep` until that
# lands.
#   bash scripts/campaign.sh LIST RUNS_DIR [JOBS]
# LIST: one run a line, `name steps flags...` (`#` starts a comment); the run folder is
# RUNS_DIR/name. Each run's output goes to RUNS_DIR/name.log. SIGTERM stops every run with a
# checkpoint (bsac's own handling).
set -uo pipefail
list=${1:?usage: campaign.sh LIST RUNS_DIR [JOBS]}
runs=${2:?usage: campaign.sh LIST RUNS_DIR [JOBS]}
jobs=${3:-2}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export BSAC_BIN=${BSAC_BIN:-$root/build/engine/bsac}
[ -x "$BSAC_BIN" ] || { echo "campaign: no bsac binary at $BSAC_BIN (build first)" >&2; exit 2; }
mkdir -p "$runs"
export RUNS_DIR=$(cd "$runs" && pwd)

# The step of the run's last evaluation row, 0 if none.
last_eval_step() {
  awk -F, '$1 == "eval" { s = $2 } END { print s + 0 }' "$1/metrics.csv" 2>/dev/null || echo 0
}
export -f last_eval_step

one_run() {
  local name=$1 steps=$2
  shift 2
  local dir=$RUNS_DIR/$name log=$RUNS_DIR/$name.log
  if [ -f "$dir/metrics.csv" ] && [ "$(last_eval_step "$dir")" -ge "$steps" ]; then
    echo "campaign: $name done"
    return 0
  fi
  if ls "$dir"/checkpoints/checkpoint-*.h5 >/dev/null 2>&1; then
    echo "campaign: $name resuming ($(date -u +%FT%TZ))"
    nice -n 19 "$BSAC_BIN" resume "$dir" --threads 1 >>"$log" 2>&1
  else
    rm -rf "$dir"
    echo "campaign: $name starting ($(date -u +%FT%TZ))"
    nice -n 19 "$BSAC_BIN" train --steps "$steps" --threads 1 --out "$dir" "$@" >>"$log" 2>&1
  fi
  local rc=$?
  echo "campaign: $name exit $rc at step $(last_eval_step "$dir") ($(date -u +%FT%TZ))"
}
export -f one_run

trap 'kill -TERM 0' TERM INT
grep -v '^\s*\(#\|$\)' "$list" | xargs -P "$jobs" -L 1 bash -c 'one_run "$@"' _
