#include "engine/checkpoint.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include "algo/bsac.h"
#include "engine/checkpoint_keeper.h"
#include "engine/replay_io.h"
#include "io/h5_file.h"
#include "tests/support/process.h"

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;
using algo::BsacLearner;

constexpr int kObs = 11, kActions = 3, kHidden = 16;

algo::BsnSpec Spec3() {
  return algo::BsnSpec("three",
                       {{"hip", {0}, {}}, {"knee", {2}, {"hip"}}, {"foot", {1}, {"hip", "knee"}}},
                       kActions);
}

std::vector<float> Scale() { return {1.0f, 0.5f, 2.0f}; }

// A learner with random weights and real optimiser state (a few updates on random data).
std::unique_ptr<BsacLearner> MakeLearner(uint64_t seed, algo::BsnSpec spec = Spec3(),
                                         algo::EntropyWeighting w = algo::EntropyWeighting::kMean,
                                         int updates = 2,
                                         algo::Variant variant = algo::Variant::kTargetQ) {
  algo::BsacConfig config;
  config.variant = variant;
  config.hidden = kHidden;
  config.seed = seed;
  config.weighting = w;
  config.shard_size = 32;
  auto learner = std::make_unique<BsacLearner>(std::move(spec), kObs, Scale(), config, 1);
  algo::ReplayBuffer rb(256, kObs, kActions, 1);
  std::mt19937 gen(static_cast<uint32_t>(seed));
  std::normal_distribution<float> n;
  for (int t = 0; t < 200; ++t) {
    std::vector<float> obs(kObs), next(kObs), act(kActions);
    for (auto& x : obs) x = n(gen);
    for (auto& x : next) x = n(gen);
    for (auto& x : act) x = std::tanh(n(gen));
    const double r = n(gen);
    const uint8_t term = t % 17 == 0, trunc = 0;
    rb.Add(obs.data(), act.data(), &r, &term, &trunc, next.data());
  }
  algo::ReplayBatch batch;
  for (int u = 0; u < updates; ++u) {
    rb.Sample(64, seed, u, batch);
    learner->Update(batch, u);
  }
  return learner;
}

CheckpointInfo MakeInfo() {
  CheckpointInfo info;
  info.task_id = "Test-v0";
  info.action_low = {-1.0, -0.5, -2.0};
  info.action_high = {1.0, 0.5, 2.0};
  info.config_toml = "[run]\ntask = \"Test-v0\"\nseed = 7\n";
  info.step = 12345;
  info.episode = 67;
  info.eval_return = 321.5;
  info.trainer_state = std::string("rng\0state\xff", 10);
  info.mujoco_version = "2.2.2";
  return info;
}

bool SameArena(const kernels::ParamArena& a, const kernels::ParamArena& b) {
  if (a.size() != b.size()) return false;
  // An empty arena (the other variant's networks) has no data pointer to compare.
  return a.size() == 0 || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// Everything a checkpoint restores, compared exactly.
void ExpectSameState(BsacLearner& a, BsacLearner& b) {
  EXPECT_TRUE(SameArena(a.actor_params(), b.actor_params()));
  EXPECT_TRUE(SameArena(a.critic_params(), b.critic_params()));
  EXPECT_TRUE(SameArena(a.critic_target_params(), b.critic_target_params()));
  EXPECT_TRUE(SameArena(a.value_params(), b.value_params()));
  EXPECT_TRUE(SameArena(a.value_target_params(), b.value_target_params()));
  for (auto [x, y] : {std::pair{&a.actor_optimizer(), &b.actor_optimizer()},
                      std::pair{&a.critic_optimizer(), &b.critic_optimizer()},
                      std::pair{&a.value_optimizer(), &b.value_optimizer()},
                      std::pair{&a.alpha_optimizer(), &b.alpha_optimizer()}}) {
    EXPECT_EQ(x->first_moment(), y->first_moment());
    EXPECT_EQ(x->second_moment(), y->second_moment());
    EXPECT_EQ(x->step_count(), y->step_count());
  }
  EXPECT_EQ(a.log_alpha(), b.log_alpha());
  EXPECT_EQ(a.updates(), b.updates());
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("bsac_ckpt_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(CheckpointTest, RoundTripRestoresEveryTensorAndAttribute) {
  for (auto w : {algo::EntropyWeighting::kMean, algo::EntropyWeighting::kPerNode}) {
    auto saved = MakeLearner(1, Spec3(), w, 3);
    ASSERT_GT(saved->actor_optimizer().step_count(), 0);  // the test can fail: state is non-trivial
    const std::string path = Path("ckpt.h5");
    SaveCheckpoint(path, *saved, MakeInfo());
    auto loaded = MakeLearner(1, Spec3(), w, 1);  // same configuration, other state
    ASSERT_FALSE(SameArena(saved->actor_params(), loaded->actor_params()));
    CheckpointInfo info;
    LoadCheckpoint(path, *loaded, &info, "Test-v0");
    ExpectSameState(*saved, *loaded);
    const CheckpointInfo want = MakeInfo();
    EXPECT_EQ(info.task_id, want.task_id);
    EXPECT_EQ(info.obs_size, kObs);
    EXPECT_EQ(info.action_size, kActions);
    EXPECT_EQ(info.action_low, want.action_low);
    EXPECT_EQ(info.action_high, want.action_high);
    EXPECT_EQ(info.bsn_toml, saved->actor().spec().ToToml());
    EXPECT_EQ(info.config_toml, want.config_toml);
    EXPECT_EQ(info.step, want.step);
    EXPECT_EQ(info.episode, want.episode);
    EXPECT_EQ(info.updates, saved->updates());
    EXPECT_EQ(info.eval_return, want.eval_return);
    EXPECT_EQ(info.trainer_state, want.trainer_state);
    EXPECT_FALSE(info.engine_version.empty());
    EXPECT_EQ(info.mujoco_version, "2.2.2");
    const CheckpointInfo meta = ReadCheckpointInfo(path);
    EXPECT_EQ(meta.step, want.step);
    EXPECT_EQ(meta.trainer_state, want.trainer_state);

    // The restored learner acts and continues exactly like the saved one.
    std::vector<float> obs(4 * kObs), a1(4 * kActions), a2(4 * kActions);
    for (size_t i = 0; i < obs.size(); ++i) obs[i] = std::sin(0.7f * i);
    saved->Act(obs.data(), 4, false, 9, a1.data());
    loaded->Act(obs.data(), 4, false, 9, a2.data());
    EXPECT_EQ(a1, a2);
    algo::ReplayBuffer rb(64, kObs, kActions, 1);
    for (int t = 0; t < 64; ++t) {
      std::vector<float> o(obs.begin() + (t % 4) * kObs, obs.begin() + (t % 4 + 1) * kObs);
      const float act[kActions] = {0.1f * (t % 3), -0.2f, 0.3f};
      const double r = t;
      const uint8_t term = t % 9 == 0, trunc = 0;
      rb.Add(o.data(), act, &r, &term, &trunc, o.data());
    }
    algo::ReplayBatch batch;
    rb.Sample(32, 1, 1, batch);
    const algo::UpdateStats s1 = saved->Update(batch, 77), s2 = loaded->Update(batch, 77);
    EXPECT_EQ(s1.critic_loss, s2.critic_loss);
    EXPECT_EQ(s1.actor_loss, s2.actor_loss);
    ExpectSameState(*saved, *loaded);
  }
}

// The V-network variant: value and value_target instead of critic_target, restored exactly;
// a file of one variant is refused by a learner of the other, naming both.
TEST_F(CheckpointTest, ValueNetworkVariantRoundTripsAndIsNotMixedUp) {
  const auto v = algo::Variant::kValueNetwork;
  auto saved = MakeLearner(5, Spec3(), algo::EntropyWeighting::kMean, 3, v);
  ASSERT_GT(saved->value_optimizer().step_count(), 0);
  SaveCheckpoint(Path("v.h5"), *saved, MakeInfo());
  auto loaded = MakeLearner(6, Spec3(), algo::EntropyWeighting::kMean, 1, v);
  ASSERT_FALSE(SameArena(saved->value_params(), loaded->value_params()));
  LoadCheckpoint(Path("v.h5"), *loaded, nullptr);
  ExpectSameState(*saved, *loaded);

  io::H5File f = io::H5File::Open(Path("v.h5"));
  EXPECT_EQ(f.GetString("critic", "variant"), "v-network");
  const auto w0 = f.Read<float>("value/layer0/weight", {kHidden, kObs});  // [H, O], no actions
  EXPECT_EQ(w0[1], saved->value_params().Param(0)[1]);
  const auto names = f.ListDatasets();
  EXPECT_EQ(std::count_if(names.begin(), names.end(),
                          [](const std::string& n) { return n.rfind("critic_target/", 0) == 0; }),
            0);

  auto target_q = MakeLearner(7);
  const auto before = std::vector<float>(target_q->actor_params().data(),
                                         target_q->actor_params().data() + target_q->actor_params().size());
  try {
    LoadCheckpoint(Path("v.h5"), *target_q, nullptr);
    FAIL() << "a v-network checkpoint loaded into a target-q learner";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'v-network'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'target-q'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(0, std::memcmp(before.data(), target_q->actor_params().data(), before.size() * 4));
  SaveCheckpoint(Path("q.h5"), *target_q, MakeInfo());
  EXPECT_THROW(LoadCheckpoint(Path("q.h5"), *loaded, nullptr), std::runtime_error);
}

TEST_F(CheckpointTest, WriteLoadWriteGivesTheSameContents) {
  auto saved = MakeLearner(3);
  SaveCheckpoint(Path("a.h5"), *saved, MakeInfo());
  auto loaded = MakeLearner(4);
  CheckpointInfo info;
  LoadCheckpoint(Path("a.h5"), *loaded, &info);
  SaveCheckpoint(Path("b.h5"), *loaded, info);
  // Identical contents, as HDF5's own h5dump prints every group, dataset and attribute. (Not
  // identical bytes: HDF5 1.10 places some metadata blocks differently from run to run, seen
  // here in about 1 of 10 writes of the same contents.)
  const auto dump_a = bsac::testing::RunProcess({"/usr/bin/h5dump", Path("a.h5")});
  const auto dump_b = bsac::testing::RunProcess({"/usr/bin/h5dump", Path("b.h5")});
  ASSERT_EQ(dump_a.exit_code, 0) << dump_a.err << " (h5dump is in Debian's hdf5-tools)";
  ASSERT_EQ(dump_b.exit_code, 0) << dump_b.err;
  // The first line names the file.
  const std::string a = dump_a.out.substr(dump_a.out.find('\n')), b = dump_b.out.substr(dump_b.out.find('\n'));
  EXPECT_GT(a.size(), 10000u);
  EXPECT_TRUE(a == b) << "h5dump outputs differ";
}

TEST_F(CheckpointTest, LayoutIsReadableWithoutOurArenas) {
  auto learner = MakeLearner(5);
  SaveCheckpoint(Path("c.h5"), *learner, MakeInfo());
  // BSAC_KEEP_CHECKPOINT=<path> keeps a copy for inspection (h5dump, h5py).
  if (const char* keep = std::getenv("BSAC_KEEP_CHECKPOINT")) {
    fs::copy_file(Path("c.h5"), keep, fs::copy_options::overwrite_existing);
  }
  const io::H5File f = io::H5File::Open(Path("c.h5"));
  EXPECT_EQ(f.GetString("/", "format"), "bsac-checkpoint");
  EXPECT_EQ(f.GetInt("/", "version"), 1);
  // foot sees obs, then hip's action 0 and knee's action 2.
  const auto& arena = learner->actor_params();
  const int k = learner->actor().eval_position(2);  // foot
  const int p = 2;
  const auto w = f.Read<float>("actor/foot/layer0/weight", {kHidden, kObs + p});
  const float* state = arena.Param(arena.Find("actor/state_projection/weight"));
  const float* parents = arena.Param(arena.Find("actor/foot/layer0_parents/weight"));
  for (int r = 0; r < kHidden; ++r) {
    for (int c = 0; c < kObs; ++c) ASSERT_EQ(w[r * (kObs + p) + c], state[(k * kHidden + r) * kObs + c]);
    for (int c = 0; c < p; ++c) ASSERT_EQ(w[r * (kObs + p) + kObs + c], parents[r * p + c]);
  }
  EXPECT_EQ(f.GetInts("actor/foot/layer0", "input_action_indices"), (std::vector<int64_t>{0, 2}));
  EXPECT_EQ(f.GetStrings("actor/foot/layer0", "inputs"),
            (std::vector<std::string>{"obs[0:11]", "action[0] of hip", "action[2] of knee"}));
  EXPECT_EQ(f.GetString("actor/foot/layer0", "activation"), "relu");
  EXPECT_EQ(f.GetInts("actor/foot/head", "action_indices"), (std::vector<int64_t>{1}));
  EXPECT_EQ(f.DatasetShape("actor/foot/head/weight"), (io::Shape{2, kHidden}));
  EXPECT_EQ(f.DatasetShape("critic/q2/layer0/weight"), (io::Shape{kHidden, kObs + kActions}));
  EXPECT_EQ(f.DatasetShape("optimizer/actor/m/foot/layer0/weight"), (io::Shape{kHidden, kObs + p}));
  EXPECT_EQ(f.GetStrings("bsn/nodes/foot", "parents"), (std::vector<std::string>{"hip", "knee"}));
  EXPECT_EQ(f.GetString("task", "id"), "Test-v0");
  EXPECT_EQ(f.Read<int64_t>("optimizer/critic/step", {})[0], learner->critic_optimizer().step_count());
}

// Expects `fn` to throw a std::runtime_error whose message contains `part`.
template <typename Fn>
void ExpectError(Fn fn, const std::string& part) {
  try {
    fn();
    ADD_FAILURE() << "no error; expected one mentioning '" << part << "'";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST_F(CheckpointTest, RejectsOtherTasksBsnsAndLayoutsWithoutTouchingTheLearner) {
  auto saved = MakeLearner(6);
  const std::string path = Path("d.h5");
  SaveCheckpoint(path, *saved, MakeInfo());
  auto target = MakeLearner(7);
  auto before = MakeLearner(7);  // an identical copy, to check nothing changed
  const auto untouched = [&] { ExpectSameState(*target, *before); };

  ExpectError([&] { LoadCheckpoint(path, *target, nullptr, "Hopper-v2"); }, "'Test-v0', not for 'Hopper-v2'");
  auto sac = MakeLearner(8, algo::MakeBsnPreset("sac", kActions));
  ExpectError([&] { LoadCheckpoint(path, *sac, nullptr); }, "another BSN");
  auto per_node = MakeLearner(8, Spec3(), algo::EntropyWeighting::kPerNode);
  ExpectError([&] { LoadCheckpoint(path, *per_node, nullptr); }, "/temperature/log_alpha");
  {
    algo::BsacConfig config;
    config.hidden = 32;
    BsacLearner wide(Spec3(), kObs, Scale(), config, 1);
    ExpectError([&] { LoadCheckpoint(path, wide, nullptr); }, "expected [32, 11]");
  }
  const auto edit = [&](const std::string& name, const std::function<void(io::H5File&)>& fn) {
    fs::copy_file(path, Path(name));
    io::H5File f = io::H5File::Open(Path(name), /*writable=*/true);
    fn(f);
    f.Close();
    return Path(name);
  };
  const std::string removed = edit("removed.h5", [](io::H5File& f) { f.Remove("critic_target/q1/layer1/bias"); });
  ExpectError([&] { LoadCheckpoint(removed, *target, nullptr); }, "/critic_target/q1/layer1/bias");
  const std::string extra = edit("extra.h5", [](io::H5File& f) {
    f.Write("actor/hip/layer2/weight", std::vector<float>{1, 2}, {2});
  });
  ExpectError([&] { LoadCheckpoint(extra, *target, nullptr); }, "/actor/hip/layer2/weight");
  const std::string reshaped = edit("reshaped.h5", [](io::H5File& f) {
    f.Remove("actor/knee/head/bias");
    f.Write("actor/knee/head/bias", std::vector<float>{1, 2, 3}, {3});
  });
  ExpectError([&] { LoadCheckpoint(reshaped, *target, nullptr); }, "/actor/knee/head/bias");
  const std::string version = edit("version.h5", [](io::H5File& f) { f.SetInt("/", "version", 2); });
  ExpectError([&] { LoadCheckpoint(version, *target, nullptr); }, "version 2");
  const std::string format = edit("format.h5", [](io::H5File& f) { f.SetString("/", "format", "bsac-replay"); });
  ExpectError([&] { LoadCheckpoint(format, *target, nullptr); }, "'bsac-replay' file");
  {
    io::H5File foreign = io::H5File::Create(Path("foreign.h5"));
    foreign.Write("data", std::vector<double>{1, 2}, {2});
  }
  ExpectError([&] { LoadCheckpoint(Path("foreign.h5"), *target, nullptr); }, "not a bsac checkpoint");
  WriteBytes(Path("text.h5"), "hello");
  ExpectError([&] { LoadCheckpoint(Path("text.h5"), *target, nullptr); }, "not an HDF5 file");
  ExpectError([&] { LoadCheckpoint(Path("none.h5"), *target, nullptr); }, "no such file");
  untouched();
}

// Runs `fn` in a child process and returns what it printed, or "crashed: ..." if it died.
// The corruption checks run there: HDF5 1.10.8 leaks metadata-cache entries when it rejects a
// damaged object header (its bug; the child ends with _exit, so the test runner stays clean),
// and a crash inside HDF5 shows as a failed test instead of ending the suite.
std::string RunInChild(const std::function<std::string()>& fn) {
  int fds[2];
  if (pipe(fds) != 0) return "crashed: no pipe";
  const pid_t child = fork();
  if (child == 0) {
    close(fds[0]);
    std::string out;
    try {
      out = fn();
    } catch (const std::exception& e) {
      out = std::string("exception: ") + e.what();
    }
    [[maybe_unused]] const ssize_t n = write(fds[1], out.data(), out.size());
    _exit(0);
  }
  close(fds[1]);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) out.append(buf, n);
  close(fds[0]);
  int status = 0;
  waitpid(child, &status, 0);
  if (!WIFEXITED(status)) return "crashed: signal " + std::to_string(WTERMSIG(status));
  return out;
}

TEST_F(CheckpointTest, TruncatedAndFlippedFilesFailCleanly) {
  auto saved = MakeLearner(9);
  const std::string path = Path("e.h5");
  SaveCheckpoint(path, *saved, MakeInfo());
  const std::string bytes = ReadBytes(path);
  const int trials = 150;
  const std::string report = RunInChild([&] {
    std::string problems;
    auto target = MakeLearner(10);
    auto before = MakeLearner(10);
    std::vector<size_t> cuts = {bytes.size() - 1};
    for (double frac : {0.0, 0.001, 0.05, 0.3, 0.5, 0.8, 0.99}) cuts.push_back(frac * bytes.size());
    for (size_t n : cuts) {
      WriteBytes(Path("cut.h5"), bytes.substr(0, n));
      try {
        LoadCheckpoint(Path("cut.h5"), *target, nullptr);
        problems += "truncated at " + std::to_string(n) + " loaded; ";
      } catch (const std::runtime_error& e) {
        if (std::string(e.what()).find("cut.h5") == std::string::npos) {
          problems += std::string("error without the file name: ") + e.what() + "; ";
        }
      }
    }
    if (!SameArena(target->actor_params(), before->actor_params())) problems += "learner changed; ";
    // A flipped byte either is detected (checksums: metadata, chunks, text) or lies in unused
    // space, where the load gives the saved state exactly.
    std::mt19937 gen(11);
    int detected = 0, harmless = 0;
    for (int t = 0; t < trials; ++t) {
      std::string damaged = bytes;
      const size_t at = std::uniform_int_distribution<size_t>(0, bytes.size() - 1)(gen);
      damaged[at] = static_cast<char>(damaged[at] ^ (1 << (t % 8)));
      WriteBytes(Path("flip.h5"), damaged);
      auto fresh = MakeLearner(10, Spec3(), algo::EntropyWeighting::kMean, 0);
      try {
        CheckpointInfo info;
        LoadCheckpoint(Path("flip.h5"), *fresh, &info);
        if (!SameArena(fresh->actor_params(), saved->actor_params()) ||
            !SameArena(fresh->critic_params(), saved->critic_params()) ||
            !SameArena(fresh->critic_target_params(), saved->critic_target_params()) ||
            fresh->actor_optimizer().second_moment() != saved->actor_optimizer().second_moment() ||
            fresh->log_alpha() != saved->log_alpha() ||
            info.config_toml != MakeInfo().config_toml ||
            info.trainer_state != MakeInfo().trainer_state) {
          problems += "flip at byte " + std::to_string(at) + " loaded different data; ";
        }
        ++harmless;
      } catch (const std::runtime_error&) {
        ++detected;
      }
    }
    return "detected " + std::to_string(detected) + " harmless " + std::to_string(harmless) +
           (problems.empty() ? "" : " problems: " + problems);
  });
  std::cout << "flipped bytes: " << report << "\n";
  EXPECT_EQ(report.find("problems"), std::string::npos) << report;
  EXPECT_EQ(report.rfind("detected ", 0), 0u) << report;
  int detected = 0, harmless = 0;
  ASSERT_EQ(std::sscanf(report.c_str(), "detected %d harmless %d", &detected, &harmless), 2) << report;
  EXPECT_EQ(detected + harmless, trials);
  EXPECT_GT(detected, trials / 2);
}

TEST_F(CheckpointTest, KilledWriterLeavesTheLastCompleteCheckpoint) {
  auto learner = MakeLearner(12);
  const std::string path = Path("latest.h5");
  CheckpointInfo info = MakeInfo();
  info.step = 0;
  SaveCheckpoint(path, *learner, info);
  std::mt19937 gen(13);
  for (int round = 0; round < 8; ++round) {
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      // Writes checkpoints with increasing steps until killed.
      CheckpointInfo i = info;
      try {
        for (int64_t s = 1;; ++s) {
          i.step = s;
          SaveCheckpoint(path, *learner, i);
        }
      } catch (...) {
        _exit(3);  // never return into the test runner from the child
      }
    }
    usleep(std::uniform_int_distribution<int>(1000, 60000)(gen));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status));
    auto fresh = MakeLearner(14, Spec3(), algo::EntropyWeighting::kMean, 0);
    CheckpointInfo got;
    ASSERT_NO_THROW(LoadCheckpoint(path, *fresh, &got)) << "round " << round;
    ExpectSameState(*fresh, *learner);
    // The killed writer's temporary is cleaned up by the next keeper.
    io::RemoveStaleTemporaries(dir_.string());
  }
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1);
}

TEST_F(CheckpointTest, KeeperKeepsTheLastKAndTheBest) {
  auto learner = MakeLearner(15);
  const std::string run = Path("run");
  {
    CheckpointKeeper keeper(run, 3);
    const double returns[] = {10, 50, 20, NAN, 30, 40};
    for (int i = 0; i < 6; ++i) {
      CheckpointInfo info = MakeInfo();
      info.step = (i + 1) * 1000;
      info.eval_return = returns[i];
      keeper.Save(*learner, info);
    }
    EXPECT_EQ(keeper.best_return(), 50);
  }
  EXPECT_EQ(CheckpointKeeper::List(run),
            (std::vector<std::string>{run + "/checkpoint-4000.h5", run + "/checkpoint-5000.h5",
                                      run + "/checkpoint-6000.h5"}));
  EXPECT_EQ(CheckpointKeeper::Latest(run), run + "/checkpoint-6000.h5");
  EXPECT_EQ(ReadCheckpointInfo(run + "/best.h5").step, 2000);
  EXPECT_FALSE(CheckpointKeeper::Latest(Path("empty")).has_value());
  CheckpointKeeper again(run, 3);  // resumes with the best so far
  EXPECT_EQ(again.best_return(), 50);
  CheckpointInfo info = MakeInfo();
  info.step = 7000;
  info.eval_return = 45;
  again.Save(*learner, info);
  EXPECT_EQ(ReadCheckpointInfo(again.BestPath()).step, 2000);
}

TEST_F(CheckpointTest, PythonLoaderMatchesTheCppActor) {
  const char* python = "/usr/bin/python3";
  if (access(python, X_OK) != 0 ||
      testing::RunProcess({python, "-c", "import h5py, numpy"}).exit_code != 0) {
    GTEST_SKIP() << "needs /usr/bin/python3 with h5py and numpy (apt-get install python3-h5py)";
  }
  auto learner = MakeLearner(18, Spec3(), algo::EntropyWeighting::kMean, 3);
  const CheckpointInfo info = MakeInfo();
  const std::string path = Path("py.h5");
  SaveCheckpoint(path, *learner, info);
  std::vector<std::string> outputs;
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<float> obs(kObs);
    std::string arg;
    for (int j = 0; j < kObs; ++j) {
      obs[j] = trial == 0 ? 0.0f : std::sin(1.3f * j + trial) * 2.0f;
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.9g", obs[j]);
      if (j > 0) arg += ',';
      arg += buf;
    }
    std::vector<std::string> argv = {python, std::string(BSAC_SOURCE_DIR) + "/tools/load_checkpoint.py", path};
    if (trial > 0) argv.insert(argv.end(), {"--obs", arg});  // trial 0: the default (zeros)
    const testing::ProcessResult r = testing::RunProcess(argv);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    outputs.push_back(r.out);
    std::vector<float> a(kActions);
    learner->Act(obs.data(), 1, /*deterministic=*/true, 0, a.data());
    std::istringstream in(r.out);
    for (int d = 0; d < kActions; ++d) {
      double py = NAN;
      ASSERT_TRUE(in >> py) << r.out;
      const double want = info.action_low[d] + (a[d] + 1.0) / 2.0 * (info.action_high[d] - info.action_low[d]);
      EXPECT_NEAR(py, want, 1e-5) << "action " << d << ", trial " << trial;
    }
  }
  EXPECT_NE(outputs[0], outputs[1]);  // the observation matters: the test can fail
}

// A buffer with wrap-around, episode ends and recycled final observations.
algo::ReplayBuffer FilledBuffer(int steps, int64_t final_capacity) {
  const int envs = 3;
  algo::ReplayBuffer rb(60, kObs, kActions, envs, final_capacity);
  std::mt19937 gen(17);
  std::normal_distribution<float> n;
  for (int t = 0; t < steps; ++t) {
    std::vector<float> obs(envs * kObs), next(envs * kObs), act(envs * kActions);
    std::vector<double> r(envs);
    std::vector<uint8_t> term(envs), trunc(envs);
    for (auto& x : obs) x = n(gen);
    for (auto& x : next) x = n(gen);
    for (auto& x : act) x = n(gen);
    for (int e = 0; e < envs; ++e) {
      r[e] = n(gen);
      term[e] = gen() % 5 == 0;
      trunc[e] = !term[e] && gen() % 7 == 0;
    }
    rb.Add(obs.data(), act.data(), r.data(), term.data(), trunc.data(), next.data());
  }
  return rb;
}

TEST_F(CheckpointTest, ReplayDumpRestoresTheBufferExactly) {
  for (int steps : {0, 7, 20, 53}) {
    const algo::ReplayBuffer rb = FilledBuffer(steps, 6);
    SaveReplayDump(Path("replay.h5"), rb);
    const algo::ReplayBuffer back = LoadReplayDump(Path("replay.h5"), rb);
    ASSERT_EQ(back.added(), rb.added());
    ASSERT_EQ(back.size(), rb.size());
    ASSERT_EQ(back.capacity(), rb.capacity());
    ASSERT_EQ(back.final_added(), rb.final_added());
    EXPECT_EQ(back.lost_final_observations(), rb.lost_final_observations());
    for (int64_t s = 0; s < rb.size(); ++s) {
      ASSERT_EQ(back.complete(s), rb.complete(s));
      if (!rb.complete(s)) continue;
      ASSERT_TRUE(std::equal(rb.next_obs_at(s), rb.next_obs_at(s) + kObs, back.next_obs_at(s)));
    }
    if (rb.size() == 0) continue;
    algo::ReplayBatch a, b;
    rb.Sample(500, 3, 4, a);
    back.Sample(500, 3, 4, b);
    EXPECT_EQ(a.obs, b.obs);
    EXPECT_EQ(a.next_obs, b.next_obs);
    EXPECT_EQ(a.action, b.action);
    EXPECT_EQ(a.reward, b.reward);
    EXPECT_EQ(a.terminated, b.terminated);
  }
}

// Peak resident memory (VmHWM) in bytes; ResetPeak() starts a new peak (Linux >= 4.0).
int64_t PeakRss() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stoll(line.substr(6)) * 1024;
  }
  return -1;
}
bool ResetPeak() { return static_cast<bool>(std::ofstream("/proc/self/clear_refs") << "5"); }

TEST_F(CheckpointTest, LargeReplayDumpNeedsNoSecondCopy) {
  if (kAddressSanitizer) GTEST_SKIP() << "AddressSanitizer's quarantine distorts peak memory";
  // A Humanoid-wide buffer of 60000 rows (90 MB of observations), written in row blocks.
  const int obs = 376, act = 17;
  const int64_t rows = 60000;
  algo::ReplayBuffer rb(rows, obs, act, 1);
  std::vector<float> o(obs), a(act);
  for (int64_t t = 0; t < rows; ++t) {
    for (int j = 0; j < obs; ++j) o[j] = std::sin(0.001f * t + j);
    const double r = 1;
    const uint8_t term = t % 1000 == 999, trunc = 0;
    rb.Add(o.data(), a.data(), &r, &term, &trunc, o.data());
  }
  if (!ResetPeak() || PeakRss() < 0) GTEST_SKIP() << "needs /proc/self/clear_refs and VmHWM";
  const int64_t base = PeakRss();
  SaveReplayDump(Path("big.h5"), rb);
  const int64_t growth = PeakRss() - base;
  EXPECT_LT(growth, rb.MemoryBytes() / 4) << "dumping grew the peak by " << growth << " bytes";
  ASSERT_TRUE(ResetPeak());
  const int64_t before_load = PeakRss();
  const algo::ReplayBuffer back = LoadReplayDump(Path("big.h5"), rb);
  EXPECT_LT(PeakRss() - before_load, rb.MemoryBytes() * 5 / 4);  // the new buffer, little more
  algo::ReplayBatch x, y;
  rb.Sample(256, 1, 2, x);
  back.Sample(256, 1, 2, y);
  EXPECT_EQ(x.obs, y.obs);
  EXPECT_EQ(x.next_obs, y.next_obs);
}

TEST_F(CheckpointTest, InconsistentReplayDumpIsRejected) {
  const algo::ReplayBuffer rb = FilledBuffer(30, 6);
  SaveReplayDump(Path("replay.h5"), rb);
  {
    io::H5File f = io::H5File::Open(Path("replay.h5"), true);
    std::vector<int64_t> index = f.Read<int64_t>("final_index", {rb.size()});
    index[0] = rb.final_added() + 5;  // points past every final observation
    f.WriteRows("final_index", io::DType::kInt64, index.data(), 0, 1);
  }
  ExpectError([&] { LoadReplayDump(Path("replay.h5"), rb); }, "slot 0");
  {
    io::H5File f = io::H5File::Open(Path("replay.h5"), true);
    f.SetInt("/", "added", rb.added() + 1);  // no longer a multiple of the env count
  }
  ExpectError([&] { LoadReplayDump(Path("replay.h5"), rb); }, "replay");
}

// Found by fuzz_replay_dump: a forged capacity allocated what the file claimed (188 GB) before
// anything was checked against the run.
TEST_F(CheckpointTest, ReplayDumpOfAnotherGeometryIsRefusedBeforeAllocating) {
  const algo::ReplayBuffer rb = FilledBuffer(10, 6);  // 30 of 60 slots: not full
  SaveReplayDump(Path("replay.h5"), rb);
  {
    io::H5File f = io::H5File::Open(Path("replay.h5"), true);
    f.SetInt("/", "capacity", int64_t{1} << 40);  // consistent with the 30 rows stored
  }
  ExpectError([&] { LoadReplayDump(Path("replay.h5"), rb); },
              "capacity 1099511627776 (final");
  const algo::ReplayBuffer other(rb.capacity() * 2, rb.obs_size(), rb.action_size(),
                                 rb.num_envs());
  SaveReplayDump(Path("replay.h5"), rb);
  ExpectError([&] { LoadReplayDump(Path("replay.h5"), other); }, "the run's buffer has capacity");
}

}  // namespace
}  // namespace bsac::engine
