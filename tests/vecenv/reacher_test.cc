// Reacher-v4 against gym reacher_v4.py (0.26.2): the reward comes from the state before the step.
#include "vecenv/reacher.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/vecenv/side_by_side.h"

namespace bsac::vecenv {
namespace {

double FingertipMinusTarget(const mjModel* m, const mjData* d, int k) {
  return d->xpos[3 * mj_name2id(m, mjOBJ_BODY, "fingertip") + k] -
         d->xpos[3 * mj_name2id(m, mjOBJ_BODY, "target") + k];
}

TEST(Reacher, MatchesReference) {
  testing::Reference ref;
  ref.frame_skip = 2;
  ref.max_episode_steps = 50;
  ref.observe = [](const mjModel* m, const mjData* d, std::vector<double>* obs) {
    obs->clear();
    for (int i = 0; i < 2; ++i) obs->push_back(std::cos(d->qpos[i]));
    for (int i = 0; i < 2; ++i) obs->push_back(std::sin(d->qpos[i]));
    testing::Append(obs, d->qpos + 2, 2);
    testing::Append(obs, d->qvel, 2);
    for (int k = 0; k < 3; ++k) obs->push_back(FingertipMinusTarget(m, d, k));
  };
  ref.before = [](const mjModel* m, const mjData* d, const std::vector<double>& a) {
    double n2 = 0;
    for (int k = 0; k < 3; ++k) n2 += FingertipMinusTarget(m, d, k) * FingertipMinusTarget(m, d, k);
    return -std::sqrt(n2) - testing::Square(a);
  };
  ref.evaluate = [](const mjModel*, const mjData*, const std::vector<double>&, double before,
                    double* reward, bool* terminated) {
    *reward = before;
    *terminated = false;
  };
  const auto stats = testing::RunSideBySide("Reacher-v4", ref, 4, 8);
  EXPECT_EQ(stats.episodes, 4);
  EXPECT_EQ(stats.truncated, 4);
}

TEST(Reacher, GoalInsideDiscAndTargetAtRest) {
  auto env = MakeEnv("Reacher-v4", 3);
  std::vector<float> obs(env->spec().obs_size);
  std::vector<double> qpos(4), qvel(4);
  for (int e = 0; e < 50; ++e) {
    env->Reset(obs.data());
    env->GetState(qpos.data(), qvel.data());
    EXPECT_LT(std::hypot(qpos[2], qpos[3]), 0.2);
    EXPECT_EQ(qvel[2], 0.0);
    EXPECT_EQ(qvel[3], 0.0);
    EXPECT_LE(std::abs(qvel[0]), 0.005);
  }
}

}  // namespace
}  // namespace bsac::vecenv
