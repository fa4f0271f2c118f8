// Ant-v4 against gym ant_v4.py (0.26.2, default arguments: use_contact_forces=False).
#include "vecenv/ant.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/vecenv/side_by_side.h"

namespace bsac::vecenv {
namespace {

TEST(Ant, MatchesReference) {
  testing::Reference ref;
  ref.frame_skip = 5;
  ref.observe = [](const mjModel*, const mjData* d, std::vector<double>* obs) {
    obs->clear();
    testing::Append(obs, d->qpos + 2, 13);
    testing::Append(obs, d->qvel, 14);
  };
  ref.before = [](const mjModel* m, const mjData* d, const std::vector<double>&) {
    return d->xpos[3 * mj_name2id(m, mjOBJ_BODY, "torso")];
  };
  ref.evaluate = [](const mjModel* m, const mjData* d, const std::vector<double>& a, double x0,
                    double* reward, bool* terminated) {
    const double x1 = d->xpos[3 * mj_name2id(m, mjOBJ_BODY, "torso")];
    const double forward = (x1 - x0) / 0.05;
    const double ctrl_cost = 0.5 * testing::Square(a);
    *reward = forward + 1.0 - ctrl_cost;
    bool finite = true;
    for (int i = 0; i < m->nq; ++i) finite = finite && std::isfinite(d->qpos[i]);
    for (int i = 0; i < m->nv; ++i) finite = finite && std::isfinite(d->qvel[i]);
    *terminated = !(finite && 0.2 <= d->qpos[2] && d->qpos[2] <= 1.0);
  };
  const auto stats = testing::RunSideBySide("Ant-v4", ref, 3, 4);
  EXPECT_EQ(stats.episodes, 3);
  EXPECT_GT(stats.abs_reward_sum, 0);
}

TEST(Ant, Spec) {
  const TaskSpec spec = GetTaskSpec("Ant-v4");
  EXPECT_EQ(spec.obs_size, 27);
  EXPECT_EQ(spec.action_size, 8);
  EXPECT_EQ(spec.nq, 15);
  EXPECT_EQ(spec.nv, 14);
  EXPECT_DOUBLE_EQ(spec.dt, 0.05);
  EXPECT_EQ(spec.actuator_names.front(), "hip_4");
}

}  // namespace
}  // namespace bsac::vecenv
