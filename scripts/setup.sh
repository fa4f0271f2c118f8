#!/usr/bin/env bash
# Installs the Debian 12 packages the engine needs (only those missing), then configures and
# builds it. Sourced by scripts/quickstart.sh and scripts/test.sh; usable alone:
#   bash scripts/setup.sh [build-dir] [extra cmake arguments...]
set -euo pipefail

BSAC_PACKAGES=(
  build-essential cmake ccache pkg-config
  libmujoco-dev libqhull-dev libeigen3-dev libtbb-dev libhdf5-dev hdf5-tools
  libgtest-dev libbenchmark-dev libcli11-dev libtomlplusplus-dev libfmt-dev nlohmann-json3-dev
  libopenblas-pthread-dev libxsmm-dev gnuplot-nox python3 python3-numpy python3-h5py
  openmpi-bin libopenmpi-dev
)

bsac_install_packages() {
  local missing=()
  for p in "${BSAC_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "== all ${#BSAC_PACKAGES[@]} Debian packages present"
    return
  fi
  echo "== installing ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
}

# bsac_build <build-dir> [cmake arguments...]
bsac_build() {
  local dir=$1
  shift
  local jobs
  jobs=$(nproc)
  echo "== configuring $dir"
  cmake -S "$BSAC_ROOT" -B "$dir" "$@" >"$dir.configure.log" 2>&1 || {
    cat "$dir.configure.log"
    return 1
  }
  echo "== building $dir with $jobs jobs"
  cmake --build "$dir" -j "$jobs"
}

BSAC_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$BSAC_ROOT"
# ccache keys on paths relative to the checkout, so that clones in other folders (CI) share it.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$BSAC_ROOT}"

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  bsac_install_packages
  dir=${1:-build}
  shift || true
  mkdir -p "$(dirname "$dir")"
  bsac_build "$dir" "$@"
fi
