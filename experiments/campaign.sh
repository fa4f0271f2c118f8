#!/usr/bin/env bash
# The reproduction issue's sweeps in the order of its items (docs/reproduction.md, "Status"), run
# one after another, two runs at a time with one thread each at nice 19, OpenBLAS overrides
# removed. Every sweep makes only what is missing: a run recorded in experiments/records/NAME is
# skipped, an interrupted one resumes from its checkpoint, a finished one is left. So after a
# stop, a reboot or a new machine, the same command continues the campaign:
#   setsid experiments/campaign.sh [BSAC] [RUNS_ROOT] >> RUNS_ROOT/campaign.out 2>&1 < /dev/null &
#   kill "$(cat RUNS_ROOT/campaign.pid)"     # stops it: every running run writes a checkpoint
#   bsac sweep experiments/NAME.toml --out RUNS_ROOT/NAME --list --jobs 2  # what is left, how long
# BSAC defaults to `bsac` on the PATH, RUNS_ROOT to /work/runs (outside the repository: run
# folders are large). Runs from the repository's root (grids name spec files relative to it).
# Record finished runs with experiments/record.sh; this script writes nothing into the repository.
set -u
bsac=${1:-bsac} root=${2:-/work/runs}
# Relative paths are the caller's, before the cd.
case $bsac in */*) bsac=$(realpath "$bsac") ;; esac
mkdir -p "$root" && root=$(realpath "$root") || exit 2
cd "$(dirname "$0")/.." || exit 2
echo $$ > "$root/campaign.pid"
# Each entry: a grid of experiments/, then optionally --runs patterns (docs/sweep.md) for a part
# of it. After items 4 and 5, item 4's grids under our defaults, SAC's runs first: they say
# whether our SAC reaches the published 1M figures, which the paper's protocol (a fixed
# temperature) does not test. Item 3's TD3 diagnostics (paper-era-episode, the one-setting
# ablations' seeds 1-2: which TD3 setting explains the gap to the TD3 paper, answered in
# docs/results.md by single seeds) come last.
items=(
  "structure-300k" "structure-hopper-300k" "baselines-300k dag*"  # item 3
  "walker2d-1m" "hopper-1m"                                       # item 4
  "humanoid-300k"                                                 # item 5
  "walker2d-1m-modern *bsn=sac_*" "hopper-1m-modern *bsn=sac_*"   # item 4, our defaults
  "walker2d-1m-modern" "hopper-1m-modern"
  "baselines-300k"                                                # item 3's diagnostics
)
# SIGTERM (the kill above), or SIGINT where the script was not started in the background of
# another script (which ignores it), stops the running sweep, which checkpoints its runs and
# exits 0, and then ends the campaign instead of starting the next sweep. (A signal to the
# sweep alone stops only that sweep; the campaign goes on with the next.)
stop=0 child=
trap 'stop=1; if [ -n "$child" ]; then kill -TERM "$child" 2>/dev/null; fi' INT TERM
stopped() { echo "campaign: stopped; run it again to continue"; rm -f "$root/campaign.pid"; exit 0; }
for item in "${items[@]}"; do
  if [ $stop -eq 1 ]; then stopped; fi
  read -r -a words <<< "$item"  # split without expanding the patterns
  name=${words[0]} only=()
  for p in "${words[@]:1}"; do only+=(--runs "$p"); done
  recorded=()
  if [ -d "experiments/records/$name" ]; then recorded=(--recorded "experiments/records/$name"); fi
  echo "campaign: $(date -u +%FT%TZ) $item"
  nice -n 19 env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$bsac" sweep "experiments/$name.toml" \
    --out "$root/$name" "${recorded[@]}" "${only[@]}" --jobs 2 &
  child=$!
  if [ $stop -eq 1 ]; then kill -TERM "$child" 2>/dev/null; fi  # a stop before child was set
  wait "$child"
  status=$?
  # A trap cuts the wait (status > 128) while the sweep still checkpoints its runs.
  while [ $status -gt 128 ] && kill -0 "$child" 2>/dev/null; do wait "$child"; status=$?; done
  child=
  if [ $stop -eq 1 ]; then stopped; fi
  # A failed run (exit 1) does not hold up the other sweeps; a grid error (2) ends the campaign.
  if [ $status -ne 0 ] && [ $status -ne 1 ]; then exit $status; fi
done
echo "campaign: $(date -u +%FT%TZ) every sweep has run"
rm -f "$root/campaign.pid"
