// Test support for algo: a learner's batch-1 actions follow every change of its actor. A batch-1
// action reads the column copies of the actor's few-input weights (algo/actor.h, ActColumns); a
// batch of two reads the parameters themselves and is the reference.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "algo/learner.h"
#include "kernels/param_arena.h"

namespace bsac::testing {

// The deterministic action of `obs` at batch 1 equals the first of a batch of two, at the start,
// after `update` and after negating the state projection's weights through `actor` (the
// learner's actor arena); each of the two changes moves the action by more than 1e-3.
inline void ExpectBatchOneActionsFollowTheActor(algo::Learner& learner, kernels::ParamArena& actor,
                                                const std::vector<float>& obs,
                                                const std::function<void()>& update) {
  const int a = learner.action_size();
  std::vector<float> pair(obs);
  pair.insert(pair.end(), obs.begin(), obs.end());
  const auto one = [&] {
    std::vector<float> action(a);
    learner.Act(obs.data(), 1, true, 0, action.data());
    return action;
  };
  const auto expect_like_two = [&](const std::vector<float>& x, const char* when) {
    std::vector<float> action(2 * a);
    learner.Act(pair.data(), 2, true, 0, action.data());
    for (int d = 0; d < a; ++d) EXPECT_NEAR(x[d], action[d], 1e-5) << when << ", action " << d;
  };
  const auto moved = [](const std::vector<float>& x, const std::vector<float>& y) {
    double most = 0;
    for (size_t d = 0; d < x.size(); ++d) most = std::max(most, double(std::abs(x[d] - y[d])));
    return most;
  };
  const auto start = one();
  expect_like_two(start, "at the start");
  update();
  const auto updated = one();
  expect_like_two(updated, "after the updates");
  EXPECT_GT(moved(updated, start), 1e-3);
  const int index = actor.Find("actor/state_projection/weight");
  float* w = actor.Param(index);
  for (int64_t i = 0; i < actor.views()[index].size; ++i) w[i] = -w[i];
  const auto written = one();
  expect_like_two(written, "after a write");
  EXPECT_GT(moved(written, updated), 1e-3);
}

}  // namespace bsac::testing
