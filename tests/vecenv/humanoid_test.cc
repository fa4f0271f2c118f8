// Humanoid-v2/v3/v4 against the formulas of shared/ENVS.md (gym humanoid.py v0.21.0, v3/v4).
#include "vecenv/humanoid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "tests/vecenv/side_by_side.h"

namespace bsac::vecenv {
namespace {

double MassCentreX(const mjModel* m, const mjData* d) {
  double mass = 0;
  double sum = 0;
  for (int b = 0; b < m->nbody; ++b) {
    mass += m->body_mass[b];
    sum += m->body_mass[b] * d->xipos[3 * b];
  }
  return sum / mass;
}

testing::Reference HumanoidReference(int version) {
  testing::Reference ref;
  ref.frame_skip = 5;
  ref.post_constraint = version == 4;
  ref.observe = [](const mjModel* m, const mjData* d, std::vector<double>* obs) {
    obs->clear();
    testing::Append(obs, d->qpos + 2, m->nq - 2);
    testing::Append(obs, d->qvel, m->nv);
    testing::Append(obs, d->cinert, 10 * m->nbody);
    testing::Append(obs, d->cvel, 6 * m->nbody);
    testing::Append(obs, d->qfrc_actuator, m->nv);
    testing::Append(obs, d->cfrc_ext, 6 * m->nbody);
  };
  ref.before = [](const mjModel* m, const mjData* d, const std::vector<double>&) {
    return MassCentreX(m, d);
  };
  ref.evaluate = [version](const mjModel* m, const mjData* d, const std::vector<double>& a,
                           double c0, double* reward, bool* terminated) {
    const double dt = 0.015;
    const double lin_vel_cost = 1.25 * (MassCentreX(m, d) - c0) / dt;
    double quad_ctrl_cost = 0;
    if (version == 2) {
      // gym v2 reads data.ctrl, which MuJoCo leaves unclipped.
      for (int j = 0; j < m->nu; ++j) quad_ctrl_cost += 0.1 * d->ctrl[j] * d->ctrl[j];
    } else {
      quad_ctrl_cost = 0.1 * testing::Square(a);
    }
    double impact = 0;
    for (int i = 0; i < 6 * m->nbody; ++i) impact += d->cfrc_ext[i] * d->cfrc_ext[i];
    const double quad_impact_cost = version == 4 ? 0.0 : std::min(0.5e-6 * impact, 10.0);
    *reward = lin_vel_cost - quad_ctrl_cost - quad_impact_cost + 5.0;
    *terminated = d->qpos[2] < 1.0 || d->qpos[2] > 2.0;
  };
  return ref;
}

class HumanoidTest : public ::testing::TestWithParam<int> {};

TEST_P(HumanoidTest, MatchesReference) {
  const std::string task = "Humanoid-v" + std::to_string(GetParam());
  const auto stats = testing::RunSideBySide(task, HumanoidReference(GetParam()), 4, 3);
  EXPECT_EQ(stats.episodes, 4);
  EXPECT_EQ(stats.terminated, 4);
  EXPECT_GT(stats.abs_reward_sum, 0);
}

TEST_P(HumanoidTest, ContactForcesOnlyInV4) {
  auto env = MakeEnv("Humanoid-v" + std::to_string(GetParam()), 5);
  std::vector<float> obs(env->spec().obs_size);
  std::vector<float> zero(env->spec().action_size, 0.0f);
  env->Reset(obs.data());
  for (int t = 0; t < 10; ++t) env->Step(zero.data(), obs.data());  // falls onto the floor
  const int nbody = env->model()->nbody;
  double sum = 0;
  for (int i = 0; i < 6 * nbody; ++i) sum += std::abs(obs[obs.size() - 6 * nbody + i]);
  if (GetParam() == 4) {
    EXPECT_GT(sum, 0) << "v4 fills cfrc_ext with mj_rnePostConstraint";
  } else {
    EXPECT_EQ(sum, 0) << "v2/v3 leave cfrc_ext zero, as under MuJoCo 2.x";
  }
}

TEST_P(HumanoidTest, Spec) {
  const TaskSpec spec = GetTaskSpec("Humanoid-v" + std::to_string(GetParam()));
  EXPECT_EQ(spec.obs_size, 376);
  EXPECT_EQ(spec.action_size, 17);
  EXPECT_EQ(spec.nq, 24);
  EXPECT_EQ(spec.nv, 23);
  EXPECT_EQ(spec.frame_skip, 5);
  EXPECT_DOUBLE_EQ(spec.dt, 0.015);
  const std::vector<std::string> names = {
      "abdomen_y",       "abdomen_z",       "abdomen_x",   "right_hip_x",     "right_hip_z",
      "right_hip_y",     "right_knee",      "left_hip_x",  "left_hip_z",      "left_hip_y",
      "left_knee",       "right_shoulder1", "right_shoulder2", "right_elbow", "left_shoulder1",
      "left_shoulder2",  "left_elbow"};
  EXPECT_EQ(spec.actuator_names, names);
  EXPECT_EQ(spec.action_low, std::vector<double>(17, -0.4));
  EXPECT_EQ(spec.action_high, std::vector<double>(17, 0.4));
}

INSTANTIATE_TEST_SUITE_P(Versions, HumanoidTest, ::testing::Values(2, 3, 4));

}  // namespace
}  // namespace bsac::vecenv
