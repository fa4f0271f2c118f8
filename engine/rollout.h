// `bsac rollout`: records one env's trajectory into a "bsac-rollout" HDF5 file (io/rollout_file.h),
// driven by uniform random actions or by a checkpoint's policy.
#pragma once

#include <cstdint>
#include <string>

namespace bsac::engine {

struct RolloutOptions {
  std::string env;          // task; with a checkpoint, empty means the checkpoint's task
  int64_t steps = 1000;
  uint64_t seed = 0;
  std::string out;          // FILE.h5
  std::string checkpoint;   // empty: random actions uniform in the bounds
  bool deterministic = false;  // policy: tanh(mean) instead of a sample
};

// Returns the number of episodes finished. Throws with a clear message on bad options.
int64_t RunRollout(const RolloutOptions& options);

}  // namespace bsac::engine
