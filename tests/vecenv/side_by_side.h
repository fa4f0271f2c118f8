// Side-by-side check of a task against a plain reference written in the test from gym's
// formulas: the same reset state (read through Env::GetResetState), the same random actions, the
// reference stepping its own mjData over the same model. Compares the float32 observations
// (|a - b| <= 1e-6 (1 + |b|)), rewards (atol 1e-6) and both flags exactly, step by step.
#pragma once

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "vecenv/registry.h"

namespace bsac::vecenv::testing {

struct Reference {
  int frame_skip = 1;
  int max_episode_steps = 1000;
  // obs of the reference's current state.
  std::function<void(const mjModel*, const mjData*, std::vector<double>*)> observe;
  // Called before the substeps; returns what `evaluate` needs of the old state (e.g. x).
  std::function<double(const mjModel*, const mjData*, const std::vector<double>& action)> before;
  // After the substeps (and mj_rnePostConstraint when `post_constraint`): reward, terminated.
  std::function<void(const mjModel*, const mjData*, const std::vector<double>& action,
                     double before, double* reward, bool* terminated)>
      evaluate;
  bool post_constraint = false;
};

struct SideBySideStats {
  int episodes = 0;
  int steps = 0;
  int terminated = 0;
  int truncated = 0;
  double abs_reward_sum = 0;
};

inline bool ObsClose(float a, double b) {
  return std::abs(static_cast<double>(a) - b) <= 1e-6 * (1 + std::abs(b));
}

// Runs `episodes` episodes of `task` with actions uniform in 1.2x the control range (so that
// the unclipped control cost is exercised). Returns statistics so that tests can check that
// they exercised what they claim.
inline SideBySideStats RunSideBySide(const std::string& task, const Reference& ref, int episodes,
                                     std::uint64_t seed) {
  SideBySideStats stats;
  auto env = MakeEnv(task, seed);
  const TaskSpec& spec = env->spec();
  const mjModel* m = env->model();
  mjData* d = mj_makeData(m);
  const int O = spec.obs_size;
  const int A = spec.action_size;
  EXPECT_EQ(spec.frame_skip, ref.frame_skip);
  EXPECT_EQ(spec.max_episode_steps, ref.max_episode_steps);
  std::vector<float> obs(O);
  std::vector<double> ref_obs;
  std::vector<double> qpos(m->nq), qvel(m->nv);
  std::vector<float> action_f(A);
  std::vector<double> action(A);
  Rng action_rng(seed + 1000);
  auto compare_obs = [&](int step) {
    ref.observe(m, d, &ref_obs);
    if (static_cast<int>(ref_obs.size()) != O) {
      ADD_FAILURE() << task << ": obs_size " << O << ", reference " << ref_obs.size();
      return false;
    }
    int bad = 0;
    for (int i = 0; i < O && bad < 5; ++i) {
      if (!ObsClose(obs[i], ref_obs[i])) {
        ++bad;
        ADD_FAILURE() << task << " episode " << stats.episodes << " step " << step << " obs[" << i
                      << "] = " << obs[i] << ", reference " << ref_obs[i];
      }
    }
    return bad == 0;
  };
  for (int e = 0; e < episodes; ++e) {
    env->Reset(obs.data());
    // The reset as gym does it, from the state the env drew (mj_forward renormalises
    // quaternions in place, so the state after the reset would not reproduce it bit for bit).
    env->GetResetState(qpos.data(), qvel.data());
    mj_resetData(m, d);
    mju_copy(d->qpos, qpos.data(), m->nq);
    mju_copy(d->qvel, qvel.data(), m->nv);
    mj_forward(m, d);
    env->GetState(qpos.data(), qvel.data());
    EXPECT_EQ(std::memcmp(qpos.data(), d->qpos, m->nq * sizeof(double)), 0) << task;
    EXPECT_EQ(std::memcmp(qvel.data(), d->qvel, m->nv * sizeof(double)), 0) << task;
    if (!compare_obs(0)) break;
    for (int t = 0;; ++t) {
      for (int j = 0; j < A; ++j) {
        const double lo = spec.action_low[j] * 1.2;
        const double hi = spec.action_high[j] * 1.2;
        action_f[j] = static_cast<float>(action_rng.Uniform(lo, hi));
        action[j] = action_f[j];
      }
      const StepResult r = env->Step(action_f.data(), obs.data());
      const double before = ref.before ? ref.before(m, d, action) : 0.0;
      mju_copy(d->ctrl, action.data(), A);
      for (int k = 0; k < ref.frame_skip; ++k) mj_step(m, d);
      if (ref.post_constraint) mj_rnePostConstraint(m, d);
      double reward = 0;
      bool terminated = false;
      ref.evaluate(m, d, action, before, &reward, &terminated);
      const bool truncated = t + 1 >= ref.max_episode_steps;
      ++stats.steps;
      stats.abs_reward_sum += std::abs(reward);
      if (std::memcmp(env->data()->qpos, d->qpos, m->nq * sizeof(double)) != 0 ||
          std::memcmp(env->data()->qvel, d->qvel, m->nv * sizeof(double)) != 0) {
        ADD_FAILURE() << task << " episode " << e << " step " << t + 1
                      << ": the simulations' states differ";
      }
      const bool obs_ok = compare_obs(t + 1);
      EXPECT_NEAR(r.reward, reward, 1e-6) << task << " episode " << e << " step " << t + 1;
      EXPECT_EQ(r.terminated, terminated) << task << " episode " << e << " step " << t + 1;
      EXPECT_EQ(r.truncated, truncated) << task << " episode " << e << " step " << t + 1;
      EXPECT_FALSE(r.diverged);
      if (!obs_ok || std::abs(r.reward - reward) > 1e-6 || r.terminated != terminated ||
          r.truncated != truncated) {
        mj_deleteData(d);
        return stats;
      }
      if (terminated || truncated) {
        stats.terminated += terminated;
        stats.truncated += truncated;
        break;
      }
    }
    ++stats.episodes;
  }
  mj_deleteData(d);
  return stats;
}

inline void Append(std::vector<double>* obs, const double* x, int n) {
  obs->insert(obs->end(), x, x + n);
}
inline void AppendClipped(std::vector<double>* obs, const double* x, int n, double lim) {
  for (int i = 0; i < n; ++i) obs->push_back(std::fmin(std::fmax(x[i], -lim), lim));
}
inline double Square(const std::vector<double>& a) {
  double s = 0;
  for (double x : a) s += x * x;
  return s;
}

}  // namespace bsac::vecenv::testing
