// PPO through the whole program: train on two envs, evaluate, resume exactly from a checkpoint
// taken in the middle of a rollout, and the numpy loader reading the checkpoint's policy
// (normalisation included).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "engine/checkpoint.h"
#include "engine/policy.h"
#include "io/h5_file.h"
#include "tests/support/files.h"
#include "tests/support/process.h"
#include "tests/support/python_loader.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;
using bsac::testing::BsacBinary;
using bsac::testing::FreshDir;
using bsac::testing::NumberDatasets;
using bsac::testing::ReadText;
using bsac::testing::RunProcess;

std::vector<std::string> Args(const fs::path& out, const std::string& steps) {
  return {BsacBinary(), "train", "--algo", "ppo", "--env", "Hopper-v2", "--envs", "2",
          "--rollout-steps", "512", "--minibatches", "8", "--epochs", "2", "--steps", steps,
          "--eval-every", "1500", "--eval-episodes", "2", "--threads", "1", "--seed", "4",
          "--out", out.string(), "-q"};
}

TEST(PpoRun, TrainsEvaluatesAndResumesExactly) {
  const fs::path whole = FreshDir("pporun_whole"), cut = FreshDir("pporun_cut");
  const auto trained = RunProcess(Args(whole, "3000"));
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const std::string last = (whole / "checkpoints" / "checkpoint-3000.h5").string();
  {
    const io::H5File f = io::H5File::Open(last);
    EXPECT_EQ(f.GetString("/", "algorithm"), "ppo");
    // 1500 steps per env: 5 rollouts of 256 steps per env, and 220 steps into the sixth.
    EXPECT_EQ(f.Read<int64_t>("rollout/iterations", {})[0], 5);
    EXPECT_EQ(f.Read<int64_t>("rollout/filled", {})[0], 220);
    // Every observation counted once: the 2 first ones and the 2 of each of the 1500 steps.
    EXPECT_NEAR(f.Read<double>("obs_normalizer/count", {})[0], 1e-4 + 3002, 1e-9);
  }

  // The same run stopped at its checkpoint of step 1500 (rollout half full) and resumed.
  ASSERT_EQ(RunProcess(Args(cut, "3000")).exit_code, 0);
  fs::remove(cut / "checkpoints" / "checkpoint-3000.h5");
  const auto resumed = RunProcess({BsacBinary(), "resume", cut.string()});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(NumberDatasets((cut / "checkpoints" / "checkpoint-3000.h5").string()),
            NumberDatasets(last));

  // Its learning rate was annealed over 3000 steps: another budget is refused (by flag or by an
  // edited config.toml) before any file changes.
  const std::string config = ReadText(cut / "config.toml");
  const auto longer = RunProcess({BsacBinary(), "resume", cut.string(), "--steps", "4000"});
  EXPECT_EQ(longer.exit_code, 2);
  EXPECT_NE(longer.err.find("cannot continue to 4000: with anneal_lr"), std::string::npos)
      << longer.err;
  EXPECT_EQ(ReadText(cut / "config.toml"), config);
  std::string edited = config;
  edited.replace(edited.find("steps = 3000"), 12, "steps = 6000");
  std::ofstream(cut / "config.toml") << edited;
  const auto edited_run = RunProcess({BsacBinary(), "resume", cut.string()});
  EXPECT_EQ(edited_run.exit_code, 2);
  EXPECT_NE(edited_run.err.find("made for 3000 steps and cannot continue to 6000"),
            std::string::npos) << edited_run.err;
  std::ofstream(cut / "config.toml") << config;
  EXPECT_EQ(NumberDatasets((cut / "checkpoints" / "checkpoint-3000.h5").string()),
            NumberDatasets(last));

  // Two threads step the envs in parallel: the same run, bit for bit.
  const fs::path two = FreshDir("pporun_two_threads");
  std::vector<std::string> args = Args(two, "3000");
  args[std::find(args.begin(), args.end(), "--threads") - args.begin() + 1] = "2";
  ASSERT_EQ(RunProcess(args).exit_code, 0);
  EXPECT_EQ(NumberDatasets((two / "checkpoints" / "checkpoint-3000.h5").string()),
            NumberDatasets(last));

  const auto eval = RunProcess({BsacBinary(), "eval", last, "--episodes", "2"});
  EXPECT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_NE(eval.out.find("over 2 episodes"), std::string::npos) << eval.out;

  // The numpy loader's action is the C++ policy's deterministic action.
  LoadedPolicy p = LoadPolicy(last, "", 0, 1);
  for (float scale : {0.3f, 40.0f}) {  // inside and beyond the observation clip
    std::vector<float> obs(11);
    for (int j = 0; j < 11; ++j) obs[j] = std::sin(0.7f * j) * scale;
    const auto py = bsac::testing::PythonLoaderAction(last, obs);
    if (!py) GTEST_SKIP() << "needs /usr/bin/python3 with h5py and numpy";
    std::vector<float> act(3);
    p.learner->Act(obs.data(), 1, true, 0, act.data());
    ASSERT_EQ(py->size(), 3u);
    for (int d = 0; d < 3; ++d) EXPECT_NEAR((*py)[d], act[d], 1e-5) << d;  // bounds [-1, 1]
  }
}

// A checkpoint whose normalisation statistics are damaged is refused before anything loads.
TEST(PpoRun, RefusesDamagedNormalisationStatistics) {
  const fs::path dir = FreshDir("pporun_damaged");
  ASSERT_EQ(RunProcess(Args(dir, "1500")).exit_code, 0);
  const std::string file = (dir / "checkpoints" / "checkpoint-1500.h5").string();
  {
    io::H5File f = io::H5File::Open(file, true);
    f.Remove("obs_normalizer/var");
    f.Write("obs_normalizer/var", std::vector<double>(11, -1.0), {11});
  }
  const auto eval = RunProcess({BsacBinary(), "eval", file, "--episodes", "1"});
  EXPECT_EQ(eval.exit_code, 2);
  EXPECT_NE(eval.err.find("/obs_normalizer/var must be finite and not negative"), std::string::npos)
      << eval.err;
}

}  // namespace
}  // namespace bsac::engine
