#!/usr/bin/env bash
# The main job: install what is missing, build, and run a short BSAC training.
set -euo pipefail
source "$(dirname "$0")/setup.sh"
bsac_install_packages
bsac_build build
./build/engine/bsac --version
