// The checkpoint loader, as `bsac eval`, `rollout --checkpoint` and `resume` use it: the
// learner is built from the file's own configuration and structure, then its tensors load.
#include <exception>
#include <string>
#include <vector>

#include "algo/learner.h"
#include "engine/checkpoint.h"
#include "engine/policy.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  bsac::fuzz::Seeds();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path =
      bsac::fuzz::DamagedCopy(bsac::fuzz::Seeds().checkpoint, "checkpoint.h5", data, size);
  try {
    bsac::engine::ReadCheckpointInfo(path);
  } catch (const std::exception&) {
  }
  try {
    bsac::engine::LoadedPolicy policy = bsac::engine::LoadPolicy(path, "", 0, 1);
    std::vector<float> obs(policy.learner->obs_size(), 0.5f);
    std::vector<float> action(policy.learner->action_size());
    policy.learner->Act(obs.data(), 1, true, 0, action.data());
  } catch (const std::exception&) {
  }
  return 0;
}
