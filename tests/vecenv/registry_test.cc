#include "vecenv/registry.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace bsac::vecenv {
namespace {

const std::vector<std::string> kExpected = {
    "Hopper-v2",      "Hopper-v3",   "Hopper-v4",          "Walker2d-v2",
    "Walker2d-v3",    "Walker2d-v4", "Humanoid-v2",        "Humanoid-v3",
    "Humanoid-v4",    "HalfCheetah-v4", "Ant-v4",          "Swimmer-v4",
    "Reacher-v4",     "InvertedPendulum-v4", "InvertedDoublePendulum-v4"};

TEST(Registry, ListsEveryTask) { EXPECT_EQ(TaskNames(), kExpected); }

TEST(Registry, UnknownNameListsKnownOnes) {
  for (const char* bad : {"hopper-v2", "Hopper-v1", "", "Humanoid"}) {
    try {
      FindTask(bad);
      FAIL() << bad;
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("\"" + std::string(bad) + "\""), std::string::npos) << msg;
      for (const std::string& name : kExpected) {
        EXPECT_NE(msg.find(name), std::string::npos) << name << " missing from: " << msg;
      }
    }
  }
  EXPECT_THROW(MakeEnv("walker2d-v4", 0), std::invalid_argument);
}

// Every task builds, its spec agrees with its model, and its observations have the declared
// size and are finite after a reset and a few steps.
TEST(Registry, EveryTaskBuildsAndSteps) {
  for (const TaskEntry& entry : Tasks()) {
    SCOPED_TRACE(std::string(entry.name));
    auto env = MakeEnv(entry.name, 1);
    const TaskSpec& spec = env->spec();
    EXPECT_EQ(spec.name, entry.name);
    EXPECT_EQ(spec.model_file, entry.model_file);
    EXPECT_EQ(spec.nq, env->model()->nq);
    EXPECT_EQ(spec.nv, env->model()->nv);
    EXPECT_EQ(spec.action_size, env->model()->nu);
    EXPECT_EQ(static_cast<int>(spec.action_low.size()), spec.action_size);
    EXPECT_EQ(static_cast<int>(spec.actuator_names.size()), spec.action_size);
    for (const std::string& n : spec.actuator_names) EXPECT_FALSE(n.empty());
    for (int j = 0; j < spec.action_size; ++j) EXPECT_LT(spec.action_low[j], spec.action_high[j]);
    EXPECT_GT(spec.dt, 0);
    EXPECT_GT(spec.max_episode_steps, 0);
    // Guard values after the row catch an observation longer than obs_size.
    std::vector<float> obs(spec.obs_size + 4, 12345.0f);
    env->Reset(obs.data());
    std::vector<float> action(spec.action_size, 0.0f);
    for (int t = 0; t < 3; ++t) env->Step(action.data(), obs.data());
    for (int i = 0; i < spec.obs_size; ++i) EXPECT_TRUE(std::isfinite(obs[i])) << i;
    for (int i = spec.obs_size; i < spec.obs_size + 4; ++i) EXPECT_EQ(obs[i], 12345.0f);
  }
}

TEST(Registry, PaperTaskSizes) {
  EXPECT_EQ(GetTaskSpec("Hopper-v2").obs_size, 11);
  EXPECT_EQ(GetTaskSpec("Walker2d-v2").obs_size, 17);
  EXPECT_EQ(GetTaskSpec("Humanoid-v2").obs_size, 376);
  EXPECT_EQ(GetTaskSpec("Reacher-v4").max_episode_steps, 50);
}

}  // namespace
}  // namespace bsac::vecenv
