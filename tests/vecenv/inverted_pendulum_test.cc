// InvertedPendulum-v4 against gym inverted_pendulum_v4.py (0.26.2).
#include "vecenv/inverted_pendulum.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/vecenv/side_by_side.h"

namespace bsac::vecenv {
namespace {

TEST(InvertedPendulum, MatchesReference) {
  testing::Reference ref;
  ref.frame_skip = 2;
  ref.observe = [](const mjModel* m, const mjData* d, std::vector<double>* obs) {
    obs->clear();
    testing::Append(obs, d->qpos, m->nq);
    testing::Append(obs, d->qvel, m->nv);
  };
  ref.evaluate = [](const mjModel* m, const mjData* d, const std::vector<double>&, double,
                    double* reward, bool* terminated) {
    *reward = 1.0;
    bool finite = true;
    for (int i = 0; i < m->nq; ++i) finite = finite && std::isfinite(d->qpos[i]);
    for (int i = 0; i < m->nv; ++i) finite = finite && std::isfinite(d->qvel[i]);
    *terminated = !finite || std::abs(d->qpos[1]) > 0.2;
  };
  const auto stats = testing::RunSideBySide("InvertedPendulum-v4", ref, 5, 1);
  EXPECT_EQ(stats.episodes, 5);
  EXPECT_EQ(stats.terminated, 5);
}

TEST(InvertedPendulum, Spec) {
  const TaskSpec spec = GetTaskSpec("InvertedPendulum-v4");
  EXPECT_EQ(spec.obs_size, 4);
  EXPECT_EQ(spec.action_size, 1);
  EXPECT_EQ(spec.action_low, std::vector<double>{-3.0});
  EXPECT_EQ(spec.action_high, std::vector<double>{3.0});
}

}  // namespace
}  // namespace bsac::vecenv
