#!/usr/bin/env bash
# Installs the Debian 12 packages the engine needs (only those missing), then configures and
# builds it. Sourced by scripts/quickstart.sh and scripts/test.sh; usable alone:
#   bash scripts/setup.sh [build-dir] [extra cmake arguments...]
set -euo pipefail

BSAC_PACKAGES=(
  build-essential cmake ccache pkg-config
  libmujoco-dev libqhull-dev libeigen3-dev libtbb-dev libhdf5-dev hdf5-tools
  libgtest-dev libbenchmark-dev libcli11-dev libtomlplusplus-dev libfmt-dev nlohmann-json3-dev
  libopenblas-pthread-dev libxsmm-dev gnuplot-nox python3 python3-numpy python3-h5py python3-pil
  openmpi-bin libopenmpi-dev
)

# CI's sanitizer passes also need clang and its libFuzzer runtime.
BSAC_CI_PACKAGES=(clang libclang-rt-14-dev)

# The ThreadSanitizer pass (scripts/test.sh): the tests that run threads, and their programs.
BSAC_TSAN_TARGETS=(pool_test mujoco_handlers_test gemm_test actor_test bsac_test td3_test
                   ppo_run_test shard_arena_test)
BSAC_TSAN_TESTS='^(Pool\.|MujocoHandlers\.|Gemm\.Concurrent|ActorPresets/.*ForwardSplit|Actor\.ForwardSplit|BsacDeterminism\.|BsacLearner\.ActOnTwoThreads|Td3Learner\.ThreadCount|ShardArena\.|PpoRun\.TrainsEvaluatesAndResumesExactly)'

# The libFuzzer harnesses (tests/fuzz).
BSAC_FUZZ_TARGETS=(fuzz_bsn_spec fuzz_run_config fuzz_grid fuzz_checkpoint fuzz_replay_dump
                   fuzz_rollout)

# The kernels' instruction sets this CPU runs, as a CMake list (BSAC_KERNEL_ISAS).
bsac_cpu_isas() {
  local isas=generic flags
  flags=$(grep -m1 '^flags' /proc/cpuinfo)
  if [[ " $flags " == *" avx2 "* && " $flags " == *" fma "* ]]; then
    isas+=";avx2"
    if [[ " $flags " == *" avx512f "* && " $flags " == *" avx512bw "* &&
          " $flags " == *" avx512dq "* && " $flags " == *" avx512vl "* ]]; then
      isas+=";avx512"
    fi
  fi
  echo "$isas"
}

# bsac_install_packages [packages...]: installs those missing (default: BSAC_PACKAGES).
bsac_install_packages() {
  local missing=() wanted=("$@")
  [ ${#wanted[@]} -gt 0 ] || wanted=("${BSAC_PACKAGES[@]}")
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "== all ${#wanted[@]} Debian packages present"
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
  # shellcheck disable=SC2086  # BSAC_BUILD_TARGETS: space-separated target names
  cmake --build "$dir" -j "$jobs" ${BSAC_BUILD_TARGETS:+--target $BSAC_BUILD_TARGETS}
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
