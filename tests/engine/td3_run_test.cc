// TD3 and DDPG through the whole program: train, evaluate, resume exactly, and the numpy loader
// reading their checkpoints' deterministic action.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "engine/checkpoint.h"
#include "engine/policy.h"
#include "engine/trainer.h"
#include "io/h5_file.h"
#include "tests/support/files.h"
#include "tests/support/process.h"
#include "tests/support/python_loader.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;
using bsac::testing::BsacBinary;
using bsac::testing::RunProcess;
using bsac::testing::FloatDatasets;
using bsac::testing::FreshDir;

struct RunCase {
  const char* algo;
  const char* bsn;
  const char* schedule;  // update_schedule
};

std::vector<std::string> Args(const RunCase& r, const fs::path& out) {
  return {BsacBinary(), "train", "--algo", r.algo, "--env", "Hopper-v2", "--bsn", r.bsn,
          "--update-schedule", r.schedule, "--hidden", "32", "--batch", "64", "--steps", "2000",
          "--random-steps", "500", "--eval-every", "1000", "--eval-episodes", "2", "--threads",
          "1", "--seed", "4", "--out", out.string(), "-q"};
}

class Td3Run : public ::testing::TestWithParam<RunCase> {};

// With update_schedule = episode the checkpoint at 1000 falls inside an episode, with updates
// still due: the resumed run must wait for that episode's end as the whole run did.
TEST_P(Td3Run, TrainsEvaluatesAndResumesExactly) {
  const RunCase run = GetParam();
  const char* algo = run.algo;
  const std::string tag = std::string(algo) + "_" + run.bsn + "_" + run.schedule;
  const fs::path whole = FreshDir("td3run_whole_" + tag), cut = FreshDir("td3run_cut_" + tag);
  ASSERT_EQ(RunProcess(Args(run, whole)).exit_code, 0);
  const std::string last = (whole / "checkpoints" / "checkpoint-2000.h5").string();
  if (std::string(run.schedule) == "episode") {
    // The case this row is for: the checkpoint at 1000 falls inside an episode, with updates
    // due (the every-step schedule has made 1000 - 500 + 1 by then).
    const auto updates = io::H5File::Open((whole / "checkpoints" / "checkpoint-1000.h5").string())
                             .GetInt("counters", "updates");
    EXPECT_LT(updates, 501);
    EXPECT_GT(updates, 0);
  }
  EXPECT_EQ(io::H5File::Open(last).GetString("/", "algorithm"), algo);
  EXPECT_TRUE(io::H5File::Open(last).Exists("actor_target"));

  // The same run, cut back to its checkpoint at 1000 (with the matching replay dump) and resumed.
  ASSERT_EQ(RunProcess(Args(run, cut)).exit_code, 0);
  fs::remove(cut / "checkpoints" / "checkpoint-2000.h5");
  // Rebuild the replay dump of step 1000 by training a third copy to 1000 steps.
  const fs::path half = FreshDir("td3run_half_" + tag);
  std::vector<std::string> h = Args(run, half);
  h[std::find(h.begin(), h.end(), "--steps") - h.begin() + 1] = "1000";
  ASSERT_EQ(RunProcess(h).exit_code, 0);
  fs::copy_file(half / "checkpoints" / "replay-1000.h5", cut / "checkpoints" / "replay-1000.h5",
                fs::copy_options::overwrite_existing);
  const auto resumed = RunProcess({BsacBinary(), "resume", cut.string()});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(FloatDatasets((cut / "checkpoints" / "checkpoint-2000.h5").string()), FloatDatasets(last));

  const auto eval = RunProcess({BsacBinary(), "eval", last, "--episodes", "2"});
  EXPECT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_NE(eval.out.find("over 2 episodes"), std::string::npos) << eval.out;

  // The numpy loader's action is the C++ policy's deterministic action.
  LoadedPolicy p = LoadPolicy(last, "", 0, 1);
  std::vector<float> obs(11);
  for (int j = 0; j < 11; ++j) obs[j] = std::sin(0.7f * j) * 1.5f;
  const auto py = bsac::testing::PythonLoaderAction(last, obs);
  if (!py) GTEST_SKIP() << "needs /usr/bin/python3 with h5py and numpy";
  std::vector<float> act(3);
  p.learner->Act(obs.data(), 1, true, 0, act.data());
  ASSERT_EQ(py->size(), 3u);
  for (int d = 0; d < 3; ++d) EXPECT_NEAR((*py)[d], act[d], 1e-5) << d;  // bounds [-1, 1]
}

INSTANTIATE_TEST_SUITE_P(Algorithms, Td3Run,
                         ::testing::Values(RunCase{"td3", "sac", "step"},
                                           RunCase{"ddpg", "sac", "step"},
                                           RunCase{"td3", "hopper-3p", "step"},
                                           RunCase{"td3", "sac", "episode"}));

}  // namespace
}  // namespace bsac::engine
