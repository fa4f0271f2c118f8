// InvertedDoublePendulum-v4 against gym inverted_double_pendulum_v4.py (0.26.2).
#include "vecenv/inverted_double_pendulum.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/vecenv/side_by_side.h"

namespace bsac::vecenv {
namespace {

TEST(InvertedDoublePendulum, MatchesReference) {
  testing::Reference ref;
  ref.frame_skip = 5;
  ref.observe = [](const mjModel*, const mjData* d, std::vector<double>* obs) {
    obs->clear();
    obs->push_back(d->qpos[0]);
    for (int i = 1; i < 3; ++i) obs->push_back(std::sin(d->qpos[i]));
    for (int i = 1; i < 3; ++i) obs->push_back(std::cos(d->qpos[i]));
    testing::AppendClipped(obs, d->qvel, 3, 10);
    testing::AppendClipped(obs, d->qfrc_constraint, 3, 10);
  };
  ref.evaluate = [](const mjModel*, const mjData* d, const std::vector<double>&, double,
                    double* reward, bool* terminated) {
    const double x = d->site_xpos[0];
    const double y = d->site_xpos[2];
    const double dist_penalty = 0.01 * x * x + (y - 2) * (y - 2);
    const double v1 = d->qvel[1], v2 = d->qvel[2];
    const double vel_penalty = 1e-3 * v1 * v1 + 5e-3 * v2 * v2;
    *reward = 10 - dist_penalty - vel_penalty;
    *terminated = y <= 1;
  };
  const auto stats = testing::RunSideBySide("InvertedDoublePendulum-v4", ref, 5, 1);
  EXPECT_EQ(stats.episodes, 5);
  EXPECT_EQ(stats.terminated, 5);
}

TEST(InvertedDoublePendulum, Spec) {
  const TaskSpec spec = GetTaskSpec("InvertedDoublePendulum-v4");
  EXPECT_EQ(spec.obs_size, 11);
  EXPECT_EQ(spec.action_size, 1);
  EXPECT_DOUBLE_EQ(spec.dt, 0.05);
}

}  // namespace
}  // namespace bsac::vecenv
