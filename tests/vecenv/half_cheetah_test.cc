// HalfCheetah-v4 against gym half_cheetah_v4.py (0.26.2).
#include "vecenv/half_cheetah.h"

#include <gtest/gtest.h>

#include "tests/vecenv/side_by_side.h"

namespace bsac::vecenv {
namespace {

TEST(HalfCheetah, MatchesReference) {
  testing::Reference ref;
  ref.frame_skip = 5;
  ref.observe = [](const mjModel*, const mjData* d, std::vector<double>* obs) {
    obs->clear();
    testing::Append(obs, d->qpos + 1, 8);
    testing::Append(obs, d->qvel, 9);
  };
  ref.before = [](const mjModel*, const mjData* d, const std::vector<double>&) {
    return d->qpos[0];
  };
  ref.evaluate = [](const mjModel*, const mjData* d, const std::vector<double>& a, double x0,
                    double* reward, bool* terminated) {
    *reward = 1.0 * (d->qpos[0] - x0) / 0.05 - 0.1 * testing::Square(a);
    *terminated = false;
  };
  const auto stats = testing::RunSideBySide("HalfCheetah-v4", ref, 3, 2);
  EXPECT_EQ(stats.episodes, 3);
  EXPECT_EQ(stats.truncated, 3);
  EXPECT_EQ(stats.terminated, 0);
}

TEST(HalfCheetah, Spec) {
  const TaskSpec spec = GetTaskSpec("HalfCheetah-v4");
  EXPECT_EQ(spec.obs_size, 17);
  EXPECT_EQ(spec.action_size, 6);
  EXPECT_DOUBLE_EQ(spec.dt, 0.05);
  EXPECT_EQ(spec.actuator_names,
            (std::vector<std::string>{"bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"}));
}

}  // namespace
}  // namespace bsac::vecenv
