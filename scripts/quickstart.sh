#!/usr/bin/env bash
# The main job: install what is missing, build, and run a short BSAC training (BSAC with the
# paper's hopper-3p network on Hopper-v2) with live progress. Leaves a run folder with the
# resolved configuration, metrics.csv, checkpoints and learning_curve.png.
#   bash scripts/quickstart.sh [extra `bsac train` flags, e.g. --steps 20000]
set -euo pipefail
source "$(dirname "$0")/setup.sh"
bsac_install_packages
bsac_build build
./build/engine/bsac --version
run="runs/quickstart-$(date +%Y%m%d-%H%M%S)"
./build/engine/bsac train --env Hopper-v2 --bsn hopper-3p --steps 150000 --eval-every 5000 \
  --seed 0 --out "$run" "$@"
echo "== results in $run: config.toml, metrics.csv, learning_curve.png, sessions.toml, checkpoints/"
