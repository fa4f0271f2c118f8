// Walker2d-v2/v3/v4 against the formulas of shared/ENVS.md.
#include "vecenv/walker2d.h"

#include <gtest/gtest.h>

#include "tests/vecenv/side_by_side.h"

namespace bsac::vecenv {
namespace {

testing::Reference WalkerReference() {
  testing::Reference ref;
  ref.frame_skip = 4;
  ref.observe = [](const mjModel*, const mjData* d, std::vector<double>* obs) {
    obs->clear();
    testing::Append(obs, d->qpos + 1, 8);
    testing::AppendClipped(obs, d->qvel, 9, 10);
  };
  ref.before = [](const mjModel*, const mjData* d, const std::vector<double>&) {
    return d->qpos[0];
  };
  ref.evaluate = [](const mjModel*, const mjData* d, const std::vector<double>& a, double x0,
                    double* reward, bool* terminated) {
    *reward = (d->qpos[0] - x0) / 0.008 + 1.0 - 1e-3 * testing::Square(a);
    const double height = d->qpos[1];
    const double angle = d->qpos[2];
    *terminated = !(height > 0.8 && height < 2.0 && angle > -1.0 && angle < 1.0);
  };
  return ref;
}

class Walker2dTest : public ::testing::TestWithParam<const char*> {};

TEST_P(Walker2dTest, MatchesReference) {
  const auto stats = testing::RunSideBySide(GetParam(), WalkerReference(), 4, 11);
  EXPECT_EQ(stats.episodes, 4);
  EXPECT_GT(stats.terminated, 0);
  EXPECT_GT(stats.abs_reward_sum, 0);
}

TEST_P(Walker2dTest, Spec) {
  const TaskSpec spec = GetTaskSpec(GetParam());
  EXPECT_EQ(spec.obs_size, 17);
  EXPECT_EQ(spec.action_size, 6);
  EXPECT_EQ(spec.nq, 9);
  EXPECT_EQ(spec.nv, 9);
  EXPECT_DOUBLE_EQ(spec.dt, 0.008);
  EXPECT_EQ(spec.actuator_names,
            (std::vector<std::string>{"thigh_joint", "leg_joint", "foot_joint",
                                      "thigh_left_joint", "leg_left_joint", "foot_left_joint"}));
}

INSTANTIATE_TEST_SUITE_P(Versions, Walker2dTest,
                         ::testing::Values("Walker2d-v2", "Walker2d-v3", "Walker2d-v4"));

}  // namespace
}  // namespace bsac::vecenv
