#include "engine/config.h"

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <stdexcept>

#include "algo/bsac.h"
#include "algo/registry.h"

namespace bsac::engine {
namespace {

double F(const RunConfig& c, const std::string& key) { return std::get<double>(c.Get(key)); }
int64_t I(const RunConfig& c, const std::string& key) { return std::get<int64_t>(c.Get(key)); }
bool B(const RunConfig& c, const std::string& key) { return std::get<bool>(c.Get(key)); }

TEST(RunConfig, TomlOverridesDefaultsAndRoundTrips) {
  RunConfig c;
  ApplyToml("env = \"Walker2d-v2\"\nbsn = \"walker2d-5p\"\nsteps = 300000\nactor_lr = 1e-3\n"
            "gamma = 1\nauto_alpha = false\nseed = 7\n",
            "run.toml", c);
  EXPECT_EQ(c.env, "Walker2d-v2");
  EXPECT_EQ(c.steps, 300000);
  EXPECT_DOUBLE_EQ(F(c, "actor_lr"), 1e-3);
  EXPECT_DOUBLE_EQ(F(c, "gamma"), 1.0);  // an integer is accepted for a float
  EXPECT_FALSE(B(c, "auto_alpha"));
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(I(c, "batch"), 256);  // untouched default
  // The typed config the learner is made from holds the same values.
  const algo::BsacConfig& b = algo::SettingsOf<algo::BsacConfig>(c.learner());
  EXPECT_EQ(b.bsn, "walker2d-5p");
  EXPECT_DOUBLE_EQ(b.actor_lr, 1e-3);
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
    EXPECT_NE(std::string(e.what()).find("actor_lr"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ApplyToml("steps = \"many\"\n", "run.toml", c), std::invalid_argument);
  EXPECT_THROW(ApplyToml("seed = -1\n", "run.toml", c), std::invalid_argument);
  EXPECT_THROW(ApplyToml("steps = [\n", "run.toml", c), std::invalid_argument);
  EXPECT_THROW(ApplyToml("gamma = [1]\n", "run.toml", c), std::invalid_argument);
  EXPECT_THROW(ApplyToml("algo = \"nope\"\n", "run.toml", c), std::invalid_argument);
  try {
    ApplyToml("variant = \"v-net\"\n", "run.toml", c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("known: target-q, v-network"), std::string::npos) << e.what();
  }
}

TEST(RunConfig, ValidateRejectsOutOfRange) {
  RunConfig c;
  EXPECT_NO_THROW(c.Validate());
  c.Set("hidden", int64_t{100});
  try {
    c.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "configuration: hidden must be a positive multiple of 16, got 100");
  }
  c = RunConfig{};
  c.Set("tau", 0.0);
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = RunConfig{};
  c.Set("replay_capacity", int64_t{100});  // below the batch of 256
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = RunConfig{};
  c.envs = 0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

// Floats are written in their shortest exact form and read back to the same bits.
TEST(RunConfig, ResolvedFloatsAreShortAndExact) {
  RunConfig c;
  c.Set("tau", 0.1 + 0.2);  // 0.30000000000000004: needs all 17 digits
  const std::string text = ToToml(c);
  EXPECT_NE(text.find("actor_lr = 0.0003\n"), std::string::npos) << text;
  EXPECT_NE(text.find("gamma = 0.99\n"), std::string::npos) << text;
  EXPECT_NE(text.find("tau = 0.30000000000000004\n"), std::string::npos) << text;
  EXPECT_NE(text.find("updates_per_step = 1.0\n"), std::string::npos) << text;
  // Another TOML reader (toml++ directly) reads the same doubles.
  const toml::table t = toml::parse(text);
  EXPECT_EQ(t["actor_lr"].value<double>().value(), 3e-4);
  EXPECT_EQ(t["tau"].value<double>().value(), 0.1 + 0.2);
  EXPECT_EQ(t["log_every_seconds"].value<double>().value(), 10.0);
  EXPECT_EQ(t["algo"].value<std::string>().value(), "bsac");
}

// v-network implies reward scale 2 and a fixed temperature, unless given; a later change of
// the variant takes the implication back.
TEST(RunConfig, VariantImpliesItsDefaults) {
  RunConfig c;
  ApplyToml("variant = \"v-network\"\n", "a.toml", c);
  EXPECT_DOUBLE_EQ(F(c, "reward_scale"), 2.0);
  EXPECT_FALSE(B(c, "auto_alpha"));
  ApplyToml("variant = \"v-network\"\nreward_scale = 5\n", "b.toml", c);
  EXPECT_DOUBLE_EQ(F(c, "reward_scale"), 5.0);
  EXPECT_FALSE(B(c, "auto_alpha"));
  RunConfig d;
  ApplyToml("variant = \"v-network\"\n", "c.toml", d);
  d.Set("variant", std::string("target-q"));
  d.ResolveImplied();
  EXPECT_DOUBLE_EQ(F(d, "reward_scale"), 1.0);
  EXPECT_TRUE(B(d, "auto_alpha"));
}

// A key of another algorithm is refused by name, not reported as unknown.
TEST(RunConfig, SettingOfAnotherAlgorithmIsRefused) {
  struct Other {
    double noise = 0.1;
  };
  static const algo::SettingsTable<Other> table =
      algo::SettingsTable<Other>().Add("other_test_noise", &Other::noise, "noise");
  algo::Algorithm other;
  other.name = "other-test";
  other.defaults = [] { return table.Make(); };
  algo::RegisterAlgorithm(other);
  RunConfig c;
  try {
    c.Set("other_test_noise", 0.2, "--other-test-noise: ");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "--other-test-noise: 'other_test_noise' is a setting of algorithm "
                 "'other-test' and does not apply to 'bsac'");
  }
  RunConfig o("other-test");
  o.Set("other_test_noise", 0.2);
  EXPECT_DOUBLE_EQ(F(o, "other_test_noise"), 0.2);
  EXPECT_THROW(o.Set("actor_lr", 1e-3), std::invalid_argument);
}

}  // namespace
}  // namespace bsac::engine
