// Hopper-v2/v3/v4 against the formulas of shared/ENVS.md (gym hopper.py v0.21.0, hopper_v3/v4).
#include "vecenv/hopper.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/vecenv/side_by_side.h"

namespace bsac::vecenv {
namespace {

using testing::Reference;

Reference HopperReference() {
  Reference ref;
  ref.frame_skip = 4;
  ref.observe = [](const mjModel*, const mjData* d, std::vector<double>* obs) {
    obs->clear();
    testing::Append(obs, d->qpos + 1, 5);
    testing::AppendClipped(obs, d->qvel, 6, 10);
  };
  ref.before = [](const mjModel*, const mjData* d, const std::vector<double>&) {
    return d->qpos[0];
  };
  ref.evaluate = [](const mjModel*, const mjData* d, const std::vector<double>& a, double x0,
                    double* reward, bool* terminated) {
    const double dt = 0.008;
    *reward = (d->qpos[0] - x0) / dt + 1.0 - 1e-3 * testing::Square(a);
    bool ok = true;
    for (int i = 0; i < 6; ++i) ok = ok && std::isfinite(d->qpos[i]) && std::isfinite(d->qvel[i]);
    for (int i = 2; i < 6; ++i) ok = ok && std::abs(d->qpos[i]) < 100;
    for (int i = 0; i < 6; ++i) ok = ok && std::abs(d->qvel[i]) < 100;
    ok = ok && d->qpos[1] > 0.7 && std::abs(d->qpos[2]) < 0.2;
    *terminated = !ok;
  };
  return ref;
}

class HopperTest : public ::testing::TestWithParam<const char*> {};

TEST_P(HopperTest, MatchesReference) {
  const auto stats = testing::RunSideBySide(GetParam(), HopperReference(), 4, 7);
  EXPECT_EQ(stats.episodes, 4);
  EXPECT_EQ(stats.terminated, 4);  // random actions make it fall
  EXPECT_GT(stats.abs_reward_sum, 0);
}

TEST_P(HopperTest, Spec) {
  const TaskSpec spec = GetTaskSpec(GetParam());
  EXPECT_EQ(spec.obs_size, 11);
  EXPECT_EQ(spec.action_size, 3);
  EXPECT_EQ(spec.nq, 6);
  EXPECT_EQ(spec.nv, 6);
  EXPECT_DOUBLE_EQ(spec.dt, 0.008);
  EXPECT_EQ(spec.actuator_names, (std::vector<std::string>{"thigh_joint", "leg_joint",
                                                          "foot_joint"}));
  EXPECT_EQ(spec.action_low, std::vector<double>(3, -1.0));
  EXPECT_EQ(spec.action_high, std::vector<double>(3, 1.0));
}

INSTANTIATE_TEST_SUITE_P(Versions, HopperTest,
                         ::testing::Values("Hopper-v2", "Hopper-v3", "Hopper-v4"));

}  // namespace
}  // namespace bsac::vecenv
