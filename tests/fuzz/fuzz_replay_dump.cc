// The replay-dump loader `bsac resume` reads next to a checkpoint.
#include <exception>
#include <string>

#include "algo/replay.h"
#include "engine/replay_io.h"
#include "io/replay_dump.h"
#include "tests/fuzz/fuzz_support.h"

namespace {
// The buffer `bsac resume` would restore into: the seed run's geometry.
const bsac::algo::ReplayBuffer& Like() {
  static const bsac::algo::ReplayBuffer like = [] {
    const bsac::io::ReplayDumpHeader h =
        bsac::io::ReplayDumpReader(bsac::fuzz::Seeds().replay).header();
    return bsac::algo::ReplayBuffer(h.capacity, h.obs_size, h.action_size, h.num_envs,
                                    h.final_capacity);
  }();
  return like;
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  Like();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path =
      bsac::fuzz::DamagedCopy(bsac::fuzz::Seeds().replay, "replay.h5", data, size);
  try {
    const bsac::algo::ReplayBuffer buffer = bsac::engine::LoadReplayDump(path, Like());
    (void)buffer.size();
  } catch (const std::exception&) {
  }
  return 0;
}
