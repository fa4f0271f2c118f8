// Swimmer-v4 against gym swimmer_v4.py (0.26.2).
#include "vecenv/swimmer.h"

#include <gtest/gtest.h>

#include "tests/vecenv/side_by_side.h"

namespace bsac::vecenv {
namespace {

TEST(Swimmer, MatchesReference) {
  testing::Reference ref;
  ref.frame_skip = 4;
  ref.observe = [](const mjModel*, const mjData* d, std::vector<double>* obs) {
    obs->clear();
    testing::Append(obs, d->qpos + 2, 3);
    testing::Append(obs, d->qvel, 5);
  };
  ref.before = [](const mjModel*, const mjData* d, const std::vector<double>&) {
    return d->qpos[0];
  };
  ref.evaluate = [](const mjModel*, const mjData* d, const std::vector<double>& a, double x0,
                    double* reward, bool* terminated) {
    *reward = (d->qpos[0] - x0) / 0.04 - 1e-4 * testing::Square(a);
    *terminated = false;
  };
  const auto stats = testing::RunSideBySide("Swimmer-v4", ref, 3, 6);
  EXPECT_EQ(stats.episodes, 3);
  EXPECT_EQ(stats.truncated, 3);
}

TEST(Swimmer, Spec) {
  const TaskSpec spec = GetTaskSpec("Swimmer-v4");
  EXPECT_EQ(spec.obs_size, 8);
  EXPECT_EQ(spec.action_size, 2);
  EXPECT_DOUBLE_EQ(spec.dt, 0.04);
}

}  // namespace
}  // namespace bsac::vecenv
