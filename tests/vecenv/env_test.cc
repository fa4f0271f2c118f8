// The Env base: reset, state access, truncation, and MuJoCo's divergence checks.
#include "vecenv/env.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "vecenv/registry.h"

namespace bsac::vecenv {
namespace {

TEST(Env, SameStreamSameEpisode) {
  auto a = MakeEnv("Walker2d-v2", 4, 1);
  auto b = MakeEnv("Walker2d-v2", 4, 1);
  auto c = MakeEnv("Walker2d-v2", 4, 2);
  const int o = a->spec().obs_size;
  std::vector<float> oa(o), ob(o), oc(o);
  a->Reset(oa.data());
  b->Reset(ob.data());
  c->Reset(oc.data());
  EXPECT_EQ(std::memcmp(oa.data(), ob.data(), o * sizeof(float)), 0);
  EXPECT_NE(std::memcmp(oa.data(), oc.data(), o * sizeof(float)), 0);
}

TEST(Env, ResetNoiseWithinBounds) {
  auto env = MakeEnv("Hopper-v4", 2);
  const mjModel* m = env->model();
  std::vector<float> obs(env->spec().obs_size);
  std::vector<double> qpos(m->nq), qvel(m->nv);
  for (int e = 0; e < 20; ++e) {
    env->Reset(obs.data());
    env->GetState(qpos.data(), qvel.data());
    for (int i = 0; i < m->nq; ++i) EXPECT_LE(std::abs(qpos[i] - m->qpos0[i]), 5e-3);
    for (int i = 0; i < m->nv; ++i) EXPECT_LE(std::abs(qvel[i]), 5e-3);
    EXPECT_EQ(env->episode_step(), 0);
  }
}

TEST(Env, SetStateThenObserve) {
  auto env = MakeEnv("Hopper-v4", 2);
  std::vector<float> obs(11);
  env->Reset(obs.data());
  std::vector<double> qpos(6, 0.0), qvel(6, 0.0);
  qpos[1] = 1.25;
  qvel[3] = 20;  // clipped to 10 in the observation
  env->SetState(qpos.data(), qvel.data());
  std::vector<double> qpos2(6), qvel2(6);
  env->GetState(qpos2.data(), qvel2.data());
  EXPECT_EQ(qpos2, qpos);
  EXPECT_EQ(qvel2, qvel);
  env->Observe(obs.data());
  EXPECT_EQ(obs[0], 1.25f);
  EXPECT_EQ(obs[5 + 3], 10.0f);
}

TEST(Env, TruncatesAtTheTimeLimit) {
  auto env = MakeEnv("Reacher-v4", 1);
  std::vector<float> obs(env->spec().obs_size);
  std::vector<float> action(env->spec().action_size, 0.1f);
  env->Reset(obs.data());
  double sum = 0;
  for (int t = 1; t <= 50; ++t) {
    const StepResult r = env->Step(action.data(), obs.data());
    sum += r.reward;
    EXPECT_EQ(r.truncated, t == 50) << t;
    EXPECT_FALSE(r.terminated);
    EXPECT_EQ(env->episode_step(), t);
  }
  EXPECT_DOUBLE_EQ(env->episode_return(), sum);
}

TEST(Env, BadQaccEndsTheEpisode) {
  auto env = MakeEnv("Hopper-v2", 1);
  std::vector<float> obs(11), last(11);
  env->Reset(obs.data());
  std::vector<double> qpos(6), qvel(6);
  env->GetState(qpos.data(), qvel.data());
  for (double& v : qvel) v = 1e9;  // below mjMAXVAL, so only the accelerations blow up
  env->SetState(qpos.data(), qvel.data());
  env->Observe(last.data());
  std::vector<float> zero(3, 0.0f);
  const StepResult r = env->Step(zero.data(), obs.data());
  EXPECT_GT(env->data()->warning[mjWARN_BADQACC].number, 0) << "the test provokes BADQACC";
  EXPECT_TRUE(r.diverged);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_EQ(std::memcmp(obs.data(), last.data(), sizeof(float) * 11), 0);
  // MuJoCo reset the simulation by itself; the env is fine after its own Reset.
  env->Reset(obs.data());
  const StepResult next = env->Step(zero.data(), obs.data());
  EXPECT_FALSE(next.diverged);
}

TEST(Env, NanStateEndsTheEpisode) {
  auto env = MakeEnv("Humanoid-v4", 1);
  std::vector<float> obs(env->spec().obs_size);
  env->Reset(obs.data());
  std::vector<double> qpos(env->spec().nq), qvel(env->spec().nv);
  env->GetState(qpos.data(), qvel.data());
  qpos[7] = std::numeric_limits<double>::quiet_NaN();
  env->SetState(qpos.data(), qvel.data());
  std::vector<float> zero(env->spec().action_size, 0.0f);
  const StepResult r = env->Step(zero.data(), obs.data());
  EXPECT_TRUE(r.diverged);
  EXPECT_TRUE(r.terminated);
}

// A snapshot taken mid-episode and restored into a fresh env continues bit for bit, through
// contacts, the next reset and the random stream (Humanoid: the derived cinert/cvel and
// qfrc_actuator in the observation must survive too).
TEST(Env, SnapshotRestoresExactly) {
  for (const char* task : {"Hopper-v2", "Humanoid-v4"}) {
    auto model = LoadTaskModel(task);
    auto a = MakeEnv(task, model, 11, 0), b = MakeEnv(task, model, 99, 5);
    const TaskSpec& spec = a->spec();
    std::vector<float> obs(spec.obs_size), obs_b(spec.obs_size), act(spec.action_size);
    Rng actions(3);
    auto next_action = [&] {
      for (auto& x : act) x = static_cast<float>(actions.Uniform(spec.action_low[0], spec.action_high[0]));
    };
    a->Reset(obs.data());
    for (int t = 0; t < 40; ++t) {
      next_action();
      if (a->Step(act.data(), obs.data()).terminated) a->Reset(obs.data());
    }
    const std::string snapshot = a->Snapshot();
    b->Reset(obs_b.data());
    b->Restore(snapshot);
    EXPECT_EQ(b->Snapshot(), snapshot);
    const Rng saved = actions;
    std::vector<float> trace_a, trace_b;
    for (int t = 0; t < 300; ++t) {
      next_action();
      const StepResult r = a->Step(act.data(), obs.data());
      trace_a.insert(trace_a.end(), obs.begin(), obs.end());
      trace_a.push_back(static_cast<float>(r.reward));
      if (r.terminated || r.truncated) a->Reset(obs.data());
    }
    actions = saved;
    for (int t = 0; t < 300; ++t) {
      next_action();
      const StepResult r = b->Step(act.data(), obs_b.data());
      trace_b.insert(trace_b.end(), obs_b.begin(), obs_b.end());
      trace_b.push_back(static_cast<float>(r.reward));
      if (r.terminated || r.truncated) b->Reset(obs_b.data());
    }
    ASSERT_EQ(trace_a.size(), trace_b.size());
    EXPECT_EQ(std::memcmp(trace_a.data(), trace_b.data(), trace_a.size() * sizeof(float)), 0) << task;
  }
}

TEST(Env, RestoreRejectsForeignOrDamagedSnapshots) {
  auto hopper = MakeEnv("Hopper-v2", 1), walker = MakeEnv("Walker2d-v2", 1);
  std::vector<float> obs(17);
  hopper->Reset(obs.data());
  walker->Reset(obs.data());
  const std::string before = walker->Snapshot();
  EXPECT_THROW(walker->Restore(hopper->Snapshot()), std::invalid_argument);
  std::string cut = walker->Snapshot();
  cut.resize(cut.size() / 2);
  EXPECT_THROW(walker->Restore(cut), std::invalid_argument);
  EXPECT_THROW(walker->Restore("not a snapshot at all"), std::invalid_argument);
  EXPECT_EQ(walker->Snapshot(), before);  // nothing changed
}

}  // namespace
}  // namespace bsac::vecenv
