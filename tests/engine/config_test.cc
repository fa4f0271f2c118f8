#include "engine/config.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace bsac::engine {
namespace {

TEST(RunConfig, TomlOverridesDefaultsAndRoundTrips) {
  RunConfig c;
  ApplyToml("env = \"Walker2d-v2\"\nbsn = \"walker2d-5p\"\nsteps = 300000\nactor_lr = 1e-3\n"
            "gamma = 1\nauto_alpha = false\nseed = 7\n",
            "run.toml", c);
  EXPECT_EQ(c.env, "Walker2d-v2");
  EXPECT_EQ(c.steps, 300000);
  EXPECT_DOUBLE_EQ(c.actor_lr, 1e-3);
  EXPECT_DOUBLE_EQ(c.gamma, 1.0);  // an integer is accepted for a float
  EXPECT_FALSE(c.auto_alpha);
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.batch, 256);  // untouched default
  RunConfig again;
  ApplyToml(ToToml(c), "resolved.toml", again);
  EXPECT_EQ(ToToml(again), ToToml(c));
}

TEST(RunConfig, BadFilesNameTheKey) {
  RunConfig c;
  try {
    ApplyToml("stepz = 10\n", "run.toml", c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'stepz'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("steps"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ApplyToml("steps = \"many\"\n", "run.toml", c), std::invalid_argument);
  EXPECT_THROW(ApplyToml("seed = -1\n", "run.toml", c), std::invalid_argument);
  EXPECT_THROW(ApplyToml("steps = [\n", "run.toml", c), std::invalid_argument);
}

TEST(RunConfig, ValidateRejectsOutOfRange) {
  RunConfig c;
  EXPECT_NO_THROW(c.Validate());
  c.hidden = 100;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = RunConfig{};
  c.entropy_weighting = "median";
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = RunConfig{};
  c.tau = 0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace bsac::engine
