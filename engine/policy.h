// A trained policy outside training: loading a checkpoint's learner (for `bsac eval` and
// `bsac rollout`), mapping its actions to the task's bounds, and evaluating it.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "algo/learner.h"
#include "vecenv/registry.h"

namespace bsac::engine {

struct EvalResult {
  std::vector<double> returns, lengths;
  double mean = 0, std = 0, min = 0, max = 0, mean_length = 0;
};

// Policy actions in [-1, 1] to the task's bounds: env = center + half * a.
struct ActionBounds {
  ActionBounds() = default;
  explicit ActionBounds(const vecenv::TaskSpec& spec);
  void ToEnv(const float* action, float* env_action, size_t count) const;  // count: E x A
  std::vector<float> center, half;
};

// Deterministic evaluation of `learner` on `episodes` fresh episodes of `task`, the pool seeded
// with `pool_seed`.
EvalResult EvaluatePolicy(algo::Learner& learner, const std::string& task, int episodes,
                          int threads, uint64_t pool_seed);

// The seed of evaluation `eval_index`'s pool in a run of `seed`.
uint64_t EvalPoolSeed(uint64_t seed, int64_t eval_index);

// The learner of a checkpoint, built from the checkpoint's own configuration and structure, for
// `task` (empty: the checkpoint's; another task must have the same sizes), its exploration noise
// seeded with `seed`. Throws std::invalid_argument naming both tasks' sizes when they differ.
struct LoadedPolicy {
  std::string task;
  std::unique_ptr<algo::Learner> learner;
};
LoadedPolicy LoadPolicy(const std::string& checkpoint, const std::string& task, uint64_t seed,
                        int threads);

// `bsac eval`: the checkpoint's deterministic policy on `episodes` (>= 1) episodes of `task`
// (empty: the checkpoint's).
EvalResult EvaluateCheckpoint(const std::string& checkpoint, int episodes, const std::string& task,
                              uint64_t seed, int threads);

}  // namespace bsac::engine
