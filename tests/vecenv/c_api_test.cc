// The C interface (libbsac_env.so) against the C++ Env it wraps, and its refusals.
#include "vecenv/c_api.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "vecenv/registry.h"

namespace bsac::vecenv {
namespace {

struct Handle {
  bsac_env* env;
  explicit Handle(bsac_env* e) : env(e) {}
  ~Handle() { bsac_env_destroy(env); }
};

// A fixed, seed-free action sequence inside [-1, 1].
float ActionAt(int t, int j) { return std::sin(0.37f * static_cast<float>(t) + 1.3f * j); }

TEST(EnvCApi, EpisodesMatchTheCppEnvBitForBit) {
  for (const char* task : {"Walker2d-v2", "Hopper-v2", "Humanoid-v2"}) {
    Handle h(bsac_env_create(task, 7, 3));
    ASSERT_NE(h.env, nullptr) << bsac_env_last_error();
    auto ref = MakeEnv(task, 7, 3);
    const TaskSpec& spec = ref->spec();
    const int o = spec.obs_size, a = spec.action_size;
    ASSERT_EQ(bsac_env_obs_size(h.env), o);
    ASSERT_EQ(bsac_env_action_size(h.env), a);
    EXPECT_EQ(bsac_env_max_episode_steps(h.env), spec.max_episode_steps);
    EXPECT_EQ(bsac_env_dt(h.env), spec.dt);
    std::vector<double> low(a), high(a);
    bsac_env_action_bounds(h.env, low.data(), high.data());
    EXPECT_EQ(low, spec.action_low);
    EXPECT_EQ(high, spec.action_high);

    std::vector<float> obs_c(o), obs_r(o), action(a);
    bsac_env_reset(h.env, obs_c.data());
    ref->Reset(obs_r.data());
    ASSERT_EQ(std::memcmp(obs_c.data(), obs_r.data(), o * sizeof(float)), 0) << task;
    int episodes = 0;
    for (int t = 0; t < 600; ++t) {
      for (int j = 0; j < a; ++j) action[j] = static_cast<float>(high[j]) * ActionAt(t, j);
      double reward = 0;
      const int flags = bsac_env_step(h.env, action.data(), obs_c.data(), &reward);
      const StepResult r = ref->Step(action.data(), obs_r.data());
      ASSERT_GE(flags, 0) << bsac_env_last_error();
      ASSERT_EQ(std::memcmp(obs_c.data(), obs_r.data(), o * sizeof(float)), 0) << task << t;
      ASSERT_EQ(reward, r.reward) << task << t;
      ASSERT_EQ((flags & BSAC_ENV_TERMINATED) != 0, r.terminated) << task << t;
      ASSERT_EQ((flags & BSAC_ENV_TRUNCATED) != 0, r.truncated) << task << t;
      if (r.terminated || r.truncated) {
        ++episodes;
        bsac_env_reset(h.env, obs_c.data());
        ref->Reset(obs_r.data());
        ASSERT_EQ(std::memcmp(obs_c.data(), obs_r.data(), o * sizeof(float)), 0) << task << t;
      }
    }
    EXPECT_GT(episodes, 0) << task << ": the sequence should end episodes, resets included";
  }
}

TEST(EnvCApi, UnknownTaskIsRefusedWithTheKnownNames) {
  EXPECT_EQ(bsac_env_create("Walker2d-v9", 0, 0), nullptr);
  const std::string message = bsac_env_last_error();
  EXPECT_NE(message.find("Walker2d-v9"), std::string::npos) << message;
  EXPECT_NE(message.find("Walker2d-v2"), std::string::npos) << message;
  EXPECT_EQ(bsac_env_create(nullptr, 0, 0), nullptr);
  EXPECT_NE(std::string(bsac_env_task_names()).find("Hopper-v2,Hopper-v3"), std::string::npos);
}

TEST(EnvCApi, NonFiniteActionIsRefusedAndChangesNothing) {
  Handle h(bsac_env_create("Hopper-v2", 1, 0));
  Handle clean(bsac_env_create("Hopper-v2", 1, 0));
  std::vector<float> obs(11), obs_clean(11), action = {0.1f, -0.2f, 0.3f};
  bsac_env_reset(h.env, obs.data());
  bsac_env_reset(clean.env, obs_clean.data());
  double reward = 0, reward_clean = 0;
  std::vector<float> bad = action;
  bad[1] = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> before = obs;
  EXPECT_EQ(bsac_env_step(h.env, bad.data(), obs.data(), &reward), -1);
  EXPECT_NE(std::string(bsac_env_last_error()).find("action[1]"), std::string::npos)
      << bsac_env_last_error();
  EXPECT_EQ(obs, before);
  bad[1] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(bsac_env_step(h.env, bad.data(), obs.data(), &reward), -1);
  // The env goes on as one that never saw the bad calls.
  EXPECT_EQ(bsac_env_step(h.env, action.data(), obs.data(), &reward), 0);
  EXPECT_EQ(bsac_env_step(clean.env, action.data(), obs_clean.data(), &reward_clean), 0);
  EXPECT_EQ(obs, obs_clean);
  EXPECT_EQ(reward, reward_clean);
}

TEST(EnvCApi, StepOutsideAnEpisodeIsRefused) {
  Handle h(bsac_env_create("Hopper-v2", 1, 0));
  std::vector<float> obs(11), action(3, 0.0f);
  double reward = 0;
  EXPECT_EQ(bsac_env_step(h.env, action.data(), obs.data(), &reward), -1);
  EXPECT_NE(std::string(bsac_env_last_error()).find("bsac_env_reset"), std::string::npos);
  bsac_env_reset(h.env, obs.data());
  // Full forward thrust tips the hopper over long before the time limit.
  std::vector<float> push = {1.0f, 1.0f, 1.0f};
  int flags = 0, steps = 0;
  while (flags == 0 && steps < 1000) {
    flags = bsac_env_step(h.env, push.data(), obs.data(), &reward);
    ++steps;
  }
  ASSERT_EQ(flags & BSAC_ENV_TERMINATED, BSAC_ENV_TERMINATED) << steps;
  EXPECT_EQ(bsac_env_step(h.env, push.data(), obs.data(), &reward), -1);
  bsac_env_reset(h.env, obs.data());
  EXPECT_GE(bsac_env_step(h.env, push.data(), obs.data(), &reward), 0);
}

TEST(EnvCApi, SnapshotRestoresTheEpisodeBitForBit) {
  Handle a(bsac_env_create("Walker2d-v2", 2, 0));
  Handle b(bsac_env_create("Walker2d-v2", 9, 0));  // another stream, to be overwritten
  std::vector<float> obs_a(17), obs_b(17), action(6);
  double ra = 0, rb = 0;
  bsac_env_reset(a.env, obs_a.data());
  for (int t = 0; t < 30; ++t) {  // small actions: the walker is still up after them
    for (int j = 0; j < 6; ++j) action[j] = 0.1f * ActionAt(t, j);
    ASSERT_EQ(bsac_env_step(a.env, action.data(), obs_a.data(), &ra), 0) << t;
  }
  std::vector<char> bytes(bsac_env_snapshot(a.env, nullptr, 0));
  ASSERT_EQ(bsac_env_snapshot(a.env, bytes.data(), bytes.size()), bytes.size());
  // b never started an episode: a refused step shows the restore brought the episode over.
  ASSERT_EQ(bsac_env_restore(b.env, bytes.data(), bytes.size()), 0) << bsac_env_last_error();
  for (int t = 30; t < 400; ++t) {
    for (int j = 0; j < 6; ++j) action[j] = ActionAt(t, j);
    const int fa = bsac_env_step(a.env, action.data(), obs_a.data(), &ra);
    const int fb = bsac_env_step(b.env, action.data(), obs_b.data(), &rb);
    ASSERT_EQ(fa, fb) << t;
    ASSERT_EQ(obs_a, obs_b) << t;
    ASSERT_EQ(ra, rb) << t;
    if (fa != 0) {  // the reset after an end draws from the restored random stream too
      bsac_env_reset(a.env, obs_a.data());
      bsac_env_reset(b.env, obs_b.data());
      ASSERT_EQ(obs_a, obs_b) << t;
    }
  }
  Handle hopper(bsac_env_create("Hopper-v2", 2, 0));
  EXPECT_EQ(bsac_env_restore(hopper.env, bytes.data(), bytes.size()), -1);
  EXPECT_NE(std::string(bsac_env_last_error()).find("bsac_env_restore"), std::string::npos);
  bytes.resize(bytes.size() / 2);
  EXPECT_EQ(bsac_env_restore(b.env, bytes.data(), bytes.size()), -1);
  EXPECT_EQ(bsac_env_restore(b.env, bytes.data(), 0), -1);
}

TEST(EnvCApi, VersionNamesMujoco) {
  EXPECT_NE(std::string(bsac_env_version()).find("MuJoCo 2.2"), std::string::npos)
      << bsac_env_version();
}

}  // namespace
}  // namespace bsac::vecenv
