#include "engine/trainer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "engine/config.h"
#include "engine/metrics.h"
#include "tests/support/process.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;
using bsac::testing::BsacBinary;
using bsac::testing::RunProcess;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  return dir;
}

RunConfig SmallHopper(const fs::path& out) {
  RunConfig c;
  c.env = "Hopper-v2";
  c.Set("bsn", std::string("hopper-3p"));
  c.Set("hidden", int64_t{64});
  c.Set("batch", int64_t{128});
  c.steps = 6000;
  c.Set("random_steps", int64_t{1000});
  c.eval_every = 3000;
  c.eval_episodes = 5;
  c.threads = 2;
  c.Set("actor_lr", 1e-3);
  c.Set("critic_lr", 1e-3);
  c.out = out.string();
  c.verbosity = 0;
  return c;
}

// A few thousand steps with small networks beat a random policy clearly. Both are measured:
// the random policy's return comes from the run's own warm-up episodes (uniform actions).
TEST(Trainer, LearnsBeyondARandomPolicyOnHopper) {
  const fs::path dir = FreshDir("trainer_learns");
  Trainer trainer(SmallHopper(dir), stdout);
  ASSERT_EQ(trainer.Run(), kExitDone);
  Curve eval, train;
  ReadMetrics((dir / "metrics.csv").string(), &eval, &train);
  double random_sum = 0;
  int random_count = 0;
  for (size_t i = 0; i < train.step.size(); ++i) {
    if (train.step[i] <= 1000) {
      random_sum += train.value[i];
      ++random_count;
    }
  }
  ASSERT_GT(random_count, 5);
  ASSERT_EQ(eval.value.size(), 2u);
  const double random_return = random_sum / random_count;
  EXPECT_GT(eval.value.back(), 3 * random_return + 50) << "random policy: " << random_return;
  EXPECT_TRUE(fs::exists(dir / "config.toml"));
  EXPECT_TRUE(fs::exists(dir / "learning_curve.png"));
}

TEST(Trainer, SameSeedSameMetrics) {
  auto run = [](const std::string& name) {
    const fs::path dir = FreshDir(name);
    RunConfig c = SmallHopper(dir);
    c.steps = 1600;
    c.Set("random_steps", int64_t{800});
    c.eval_every = 800;
    Trainer(c, stdout).Run();
    Curve eval, train;
    ReadMetrics((dir / "metrics.csv").string(), &eval, &train);
    return std::make_pair(eval.value, train.value);
  };
  EXPECT_EQ(run("trainer_seed_a"), run("trainer_seed_b"));
}

// --variant v-network sets the paper's defaults (reward scale 2, fixed temperature) under the
// settings given; the run writes value_loss and continues from its checkpoint.
TEST(BsacTrain, ValueNetworkVariantRunsWithThePapersDefaults) {
  const fs::path dir = FreshDir("trainer_vnet");
  const std::vector<std::string> common = {"--env", "Hopper-v2", "--bsn", "hopper-3p", "--hidden", "32",
                                           "--batch", "64", "--random-steps", "300", "--eval-every", "400",
                                           "--eval-episodes", "1", "--threads", "1", "-q"};
  std::vector<std::string> argv = {BsacBinary(), "train", "--out", dir.string(), "--steps", "800",
                                   "--variant", "v-network"};
  argv.insert(argv.end(), common.begin(), common.end());
  const auto r = RunProcess(argv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  RunConfig c;
  std::ifstream in(dir / "config.toml");
  ApplyToml(std::string(std::istreambuf_iterator<char>(in), {}), "config.toml", c);
  EXPECT_EQ(std::get<std::string>(c.Get("variant")), "v-network");
  EXPECT_EQ(std::get<double>(c.Get("reward_scale")), 2.0);
  EXPECT_FALSE(std::get<bool>(c.Get("auto_alpha")));
  std::ifstream metrics(dir / "metrics.csv");
  std::string header, row, last;
  std::getline(metrics, header);
  EXPECT_NE(header.find(",mean_q,value_loss,"), std::string::npos) << header;
  while (std::getline(metrics, row)) last = row;
  EXPECT_EQ(std::count(last.begin(), last.end(), ','), std::count(header.begin(), header.end(), ','));
  // An explicit setting wins over the variant's default, from a flag or from a file.
  const fs::path dir2 = FreshDir("trainer_vnet_flags");
  fs::create_directories(dir2.parent_path());
  const fs::path file = fs::path(::testing::TempDir()) / "vnet.toml";
  std::ofstream(file) << "variant = \"v-network\"\nauto_alpha = true\n";
  argv = {BsacBinary(), "train", "--out", dir2.string(), "--steps", "10", "--config", file.string(),
          "--reward-scale", "5"};
  argv.insert(argv.end(), common.begin(), common.end());
  ASSERT_EQ(RunProcess(argv).exit_code, 0);
  RunConfig c2;
  std::ifstream in2(dir2 / "config.toml");
  ApplyToml(std::string(std::istreambuf_iterator<char>(in2), {}), "config.toml", c2);
  EXPECT_EQ(std::get<double>(c2.Get("reward_scale")), 5.0);
  EXPECT_TRUE(std::get<bool>(c2.Get("auto_alpha")));
  // And evaluates from its checkpoint (the learner is rebuilt from the file's configuration).
  const auto eval = RunProcess({BsacBinary(), "eval", (dir / "checkpoints" / "best.h5").string(),
                                "--episodes", "1"});
  EXPECT_EQ(eval.exit_code, 0) << eval.err;
}

TEST(BsacTrain, BadInputFailsCleanlyAndWritesNothing) {
  const fs::path dir = FreshDir("trainer_bad");
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--env", "Hopper-v9"}, "Hopper-v2"},              // the known names are listed
      {{"--env", "Walker2d-v2", "--bsn", "hopper-3p"}, "hopper-3p"},
      {{"--bsn", "nonsense"}, "unknown BSN preset"},
      {{"--hidden", "100"}, "multiple of 16"},
      {{"--steps", "ten"}, "steps"},
      {{"--entropy-weighting", "median"}, "median"},
      {{"--variant", "v2"}, "known: target-q, v-network"},
      {{"--reward-scale", "0"}, "reward_scale"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> argv = {BsacBinary(), "train", "--out", dir.string()};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    const auto r = RunProcess(argv);
    EXPECT_NE(r.exit_code, 0) << c.args[0];
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir)) << "a failed start left " << dir;
  }
  // An output folder that cannot be created.
  const auto r = RunProcess({BsacBinary(), "train", "--out", "/proc/bsac-run", "--steps", "10"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("/proc/bsac-run"), std::string::npos) << r.err;
}

TEST(BsacTrain, RefusesAFolderThatHoldsARun) {
  const fs::path dir = FreshDir("trainer_twice");
  fs::create_directories(dir);
  std::ofstream(dir / "config.toml") << "steps = 1\n";
  const auto r = RunProcess({BsacBinary(), "train", "--out", dir.string(), "--steps", "10"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("bsac resume"), std::string::npos) << r.err;
}

TEST(BsacEval, EvaluatesACheckpointAndRejectsAnotherTask) {
  const fs::path dir = FreshDir("trainer_eval");
  RunConfig c = SmallHopper(dir);
  c.steps = 1200;
  c.Set("random_steps", int64_t{600});
  c.eval_every = 600;
  ASSERT_EQ(Trainer(c, stdout).Run(), kExitDone);
  const std::string best = (dir / "checkpoints" / "best.h5").string();
  auto r = RunProcess({BsacBinary(), "eval", best, "--episodes", "3"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("over 3 episodes"), std::string::npos) << r.out;
  // The same policy evaluates identically (deterministic actions, seeded resets).
  const auto again = RunProcess({BsacBinary(), "eval", best, "--episodes", "3"});
  EXPECT_EQ(again.out, r.out);
  r = RunProcess({BsacBinary(), "eval", best, "--env", "Walker2d-v2"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("was made for Hopper-v2 (11 observations, 3 actions); Walker2d-v2 has 17 "
                       "observations and 6 actions"),
            std::string::npos)
      << r.err;
  // Input errors exit 2, as every other one does, and say what was wrong.
  r = RunProcess({BsacBinary(), "eval", best, "--episodes", "0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--episodes must be at least 1"), std::string::npos) << r.err;
  r = RunProcess({BsacBinary(), "eval", (dir / "missing.h5").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing.h5"), std::string::npos) << r.err;
}

// A run started from a spec file evaluates from its checkpoint alone: the file may be gone.
TEST(BsacEval, UsesTheCheckpointsBsnNotTheSpecFile) {
  const fs::path dir = FreshDir("trainer_eval_specfile");
  const fs::path spec = fs::path(::testing::TempDir()) / "trainer_eval_spec.toml";
  std::ofstream(spec) << "name = \"two-part\"\n[[node]]\nname = \"hip\"\nactions = [0]\n"
                         "[[node]]\nname = \"rest\"\nactions = [1, 2]\nparents = [\"hip\"]\n";
  RunConfig c = SmallHopper(dir);
  c.Set("bsn", spec.string());
  c.steps = 800;
  c.Set("random_steps", int64_t{600});
  c.eval_every = 800;
  ASSERT_EQ(Trainer(c, stdout).Run(), kExitDone);
  fs::remove(spec);
  const auto r = RunProcess({BsacBinary(), "eval", (dir / "checkpoints" / "best.h5").string(),
                             "--episodes", "2"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("over 2 episodes"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace bsac::engine
