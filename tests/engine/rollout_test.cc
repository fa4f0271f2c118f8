#include "engine/rollout.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "io/rollout_file.h"
#include "tests/support/process.h"
#include "vecenv/registry.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;
using bsac::testing::BsacBinary;
using bsac::testing::RunProcess;

// `bsac rollout` records what the env did: replaying the recorded actions on a fresh env of the
// same seed reproduces every observation, reward and flag bit for bit.
TEST(BsacRollout, RandomRolloutReplaysExactly) {
  const fs::path file = fs::path(::testing::TempDir()) / "rollout_cli.h5";
  fs::remove(file);
  const auto r = RunProcess({BsacBinary(), "rollout", "--env", "Hopper-v2", "--steps", "1500",
                             "--seed", "4", "--out", file.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const io::Rollout ro = io::ReadRollout(file.string());
  ASSERT_EQ(ro.steps, 1500);
  EXPECT_EQ(ro.header.env, "Hopper-v2");
  EXPECT_EQ(ro.header.frame_skip, 4);
  const int o = ro.header.obs_size, a = ro.header.action_size, nq = ro.header.nq;
  auto env = vecenv::MakeEnv("Hopper-v2", 4, 0);
  std::vector<float> obs(o);
  env->Reset(obs.data());
  int episodes = 0;
  std::vector<double> qpos(nq), qvel(ro.header.nv);
  for (int64_t t = 0; t < ro.steps; ++t) {
    ASSERT_EQ(std::memcmp(obs.data(), ro.obs.data() + t * o, o * sizeof(float)), 0) << t;
    env->GetState(qpos.data(), qvel.data());
    ASSERT_EQ(std::memcmp(qpos.data(), ro.qpos.data() + t * nq, nq * sizeof(double)), 0) << t;
    ASSERT_EQ(ro.episode_step[t], env->episode_step()) << t;
    for (int j = 0; j < a; ++j) {
      ASSERT_GE(ro.action[t * a + j], -1.0f);
      ASSERT_LE(ro.action[t * a + j], 1.0f);
    }
    const vecenv::StepResult s = env->Step(ro.action.data() + t * a, obs.data());
    ASSERT_EQ(s.reward, ro.reward[t]) << t;
    ASSERT_EQ(s.terminated, ro.terminated[t] != 0) << t;
    ASSERT_EQ(s.truncated, ro.truncated[t] != 0) << t;
    ASSERT_EQ(std::memcmp(obs.data(), ro.next_obs.data() + t * o, o * sizeof(float)), 0) << t;
    if (s.terminated || s.truncated) {
      ++episodes;
      env->Reset(obs.data());
    }
  }
  EXPECT_GT(episodes, 10);  // random Hopper falls quickly: resets are part of the check
}

TEST(BsacRollout, BadOptionsAreClearErrors) {
  EXPECT_THROW(RunRollout({"Hopper-v2", 0, 0, "/tmp/x.h5", "", false}), std::invalid_argument);
  EXPECT_THROW(RunRollout({"", 10, 0, "/tmp/x.h5", "", false}), std::invalid_argument);
  EXPECT_THROW(RunRollout({"Nope-v0", 10, 0, "/tmp/x.h5", "", false}), std::invalid_argument);
  const auto r = RunProcess({BsacBinary(), "rollout", "--env", "Hopper-v2", "--steps", "10",
                             "--out", "/nonexistent-dir/x.h5"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("/nonexistent-dir"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace bsac::engine
