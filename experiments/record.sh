#!/usr/bin/env bash
# Copies the finished runs of a sweep (config.toml, metrics.csv, sessions.toml: what a report
# needs) into a records folder in the repository, with the grid as grid.toml (docs/sweep.md,
# "Keeping results across machines"). Runs already recorded are copied again (a run extended to
# a larger budget replaces its record).
#   experiments/record.sh GRID.toml RUNS_DIR RECORDS_DIR [BSAC]
#   experiments/record.sh experiments/hopper-300k.toml /work/runs/hopper-300k experiments/records/hopper-300k
set -eu
if [ $# -lt 3 ]; then sed -n '2,7p' "$0" >&2; exit 2; fi
grid=$1 runs=$2 rec=$3 bsac=${4:-bsac}
mkdir -p "$rec"
cp "$grid" "$rec/grid.toml"
"$bsac" sweep "$grid" --out "$runs" --list |
  awk '$2 == "done" {print $1}' | while read -r run; do
    mkdir -p "$rec/$run"
    cp "$runs/$run/"{config.toml,metrics.csv} "$rec/$run/"
    if [ -f "$runs/$run/sessions.toml" ]; then cp "$runs/$run/sessions.toml" "$rec/$run/"; fi
    echo "recorded $run"
  done
