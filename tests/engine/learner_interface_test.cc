// An algorithm added through algo/registry.h and the Learner interface alone, here in a test:
// the engine trains, checkpoints, resumes and evaluates it without knowing it. The toy learner
// is a linear tanh policy pulled towards a fixed action at the running mean of the
// observations; its state (weights, Adam moments, a target copy, the running mean) lives in
// network rows only, so its checkpoints are its whole state.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "algo/registry.h"
#include "engine/checkpoint.h"
#include "engine/checkpoint_keeper.h"
#include "engine/metrics.h"
#include "engine/policy.h"
#include "engine/trainer.h"
#include "io/h5_file.h"
#include "kernels/rng.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;

struct ToyConfig {
  double lr = 0.01;
  double tau = 0.5;
  int64_t warmup = 100;
  double goal = 0.25;  // the action the policy learns at the mean observation
};

const algo::SettingsTable<ToyConfig>& ToyTable() {
  static const algo::SettingsTable<ToyConfig> table =
      algo::SettingsTable<ToyConfig>()
          .Add("toy_lr", &ToyConfig::lr, "Adam's learning rate", algo::Positive<double>())
          .Add("toy_tau", &ToyConfig::tau, "target smoothing", algo::InRange(0.0, 1.0))
          .Add("toy_warmup", &ToyConfig::warmup, "uniform steps first", algo::AtLeast<int64_t>(0))
          .Add("toy_goal", &ToyConfig::goal, "target action", algo::InRange(-0.9, 0.9));
  return table;
}

class ToyLearner final : public algo::Learner {
 public:
  ToyLearner(const ToyConfig& c, const algo::LearnerContext& ctx)
      : c_(c),
        o_(ctx.obs_size),
        a_(ctx.action_size),
        seed_(ctx.seed),
        settings_(ToyTable().Make(c)),
        w_(size_t(a_) * (o_ + 1), 0.0f),
        target_(w_.size(), 0.0f),
        grad_(w_.size(), 0.0f),
        mean_(size_t(o_) + 1, 0.0f),
        adam_(static_cast<int64_t>(w_.size()), kernels::AdamConfig{c.lr}) {
    kernels::FillUniform(w_.data(), static_cast<int64_t>(w_.size()), -0.1f, 0.1f, seed_, 7);
    target_ = w_;
  }
  std::string algorithm() const override { return "toy"; }
  std::string Summary() const override { return "a toy linear policy"; }
  const algo::Settings& settings() const override { return *settings_; }
  int obs_size() const override { return o_; }
  int action_size() const override { return a_; }

  void Act(const float* obs, int count, bool deterministic, uint64_t stream,
           float* action) override {
    std::vector<float> noise(size_t(count) * a_, 0.0f);
    if (!deterministic) kernels::FillUniform(noise.data(), count * a_, -0.1f, 0.1f, seed_, stream);
    for (int e = 0; e < count; ++e) {
      for (int j = 0; j < a_; ++j) action[e * a_ + j] = std::tanh(Linear(j, obs + e * o_)) + noise[e * a_ + j];
    }
  }
  void Explore(const float* obs, int count, int64_t step, float* action) override {
    if (step < c_.warmup) {
      kernels::FillUniform(action, count * a_, -1.0f, 1.0f, seed_, 11, uint64_t(step) * a_);
    } else {
      Act(obs, count, false, 1000 + uint64_t(step), action);
    }
  }
  int64_t learning_starts() const override { return c_.warmup; }
  void Observe(const algo::Transitions& t) override {
    // Running mean of the observations; mean_[o_] counts them.
    const float n = mean_[o_] + 1.0f;
    for (int i = 0; i < o_; ++i) mean_[i] += (t.obs[i] - mean_[i]) / n;
    mean_[o_] = n;
  }
  void Learn(int64_t steps) override {
    while (updates_ < steps - c_.warmup) {
      // L = sum_j (tanh(W_j m + b_j) - goal)^2 at the mean observation m.
      loss_ = 0;
      std::fill(grad_.begin(), grad_.end(), 0.0f);
      for (int j = 0; j < a_; ++j) {
        const float y = std::tanh(Linear(j, mean_.data()));
        const float d = y - static_cast<float>(c_.goal);
        loss_ += double{d} * d;
        const float dz = 2 * d * (1 - y * y);
        float* g = grad_.data() + size_t(j) * (o_ + 1);
        for (int i = 0; i < o_; ++i) g[i] = dz * mean_[i];
        g[o_] = dz;
      }
      adam_.Step(w_.data(), grad_.data());
      for (size_t i = 0; i < w_.size(); ++i) {
        target_[i] = static_cast<float>((1 - c_.tau) * target_[i] + c_.tau * w_[i]);
      }
      ++updates_;
    }
  }
  std::vector<algo::MetricColumn> MetricColumns() const override { return {{"toy_loss", true}}; }
  std::vector<double> Metrics() const override { return {loss_}; }
  void SetMetrics(const std::vector<double>& v) override { loss_ = v.at(0); }
  int64_t updates() const override { return updates_; }
  void set_updates(int64_t n) override { updates_ = n; }

  std::vector<algo::NetworkRow> Networks() override {
    const int64_t n = static_cast<int64_t>(w_.size());
    algo::NetworkRow policy;
    policy.name = "policy";
    policy.params = w_.data();
    policy.size = n;
    policy.covered = n;
    policy.tensors = {{"weight", {a_, o_ + 1}, {{0, 0, n}}}};
    policy.optimizer = &adam_;
    policy.target = target_.data();
    policy.target_name = "policy_target";
    policy.attributes = {{"", "network", std::string("a = tanh(weight [obs, 1])")}};
    algo::NetworkRow stats;
    stats.name = "obs_stats";
    stats.params = mean_.data();
    stats.size = o_ + 1;
    stats.covered = o_ + 1;
    stats.tensors = {{"mean", {o_}, {{0, 0, o_}}}, {"count", {1}, {{o_, 0, 1}}}};
    return {policy, stats};
  }

  const std::vector<float>& weights() const { return w_; }

 private:
  float Linear(int j, const float* x) const {
    const float* w = w_.data() + size_t(j) * (o_ + 1);
    float z = w[o_];
    for (int i = 0; i < o_; ++i) z += w[i] * x[i];
    return z;
  }

  ToyConfig c_;
  int o_, a_;
  uint64_t seed_;
  std::unique_ptr<algo::Settings> settings_;
  std::vector<float> w_, target_, grad_, mean_;
  kernels::Adam adam_;
  int64_t updates_ = 0;
  double loss_ = 0;
};

void RegisterToy() {
  algo::Algorithm toy;
  toy.name = "toy";
  toy.summary = "a linear policy for tests";
  toy.defaults = [] { return ToyTable().Make(); };
  toy.label = [](const algo::Settings&) { return std::string("toy"); };
  toy.check = [](const algo::Settings&, const algo::LearnerContext&) {};
  toy.create = [](const algo::Settings& s, const algo::LearnerContext& ctx) {
    return std::unique_ptr<algo::Learner>(
        std::make_unique<ToyLearner>(algo::SettingsOf<ToyConfig>(s), ctx));
  };
  algo::RegisterAlgorithm(toy);
}

RunConfig ToyRun(const fs::path& out) {
  RegisterToy();
  RunConfig c("toy");
  c.env = "InvertedPendulum-v4";
  c.steps = 1200;
  c.eval_every = 300;
  c.eval_episodes = 2;
  c.keep_checkpoints = 10;
  c.threads = 1;
  c.seed = 5;
  c.verbosity = 0;
  c.out = out.string();
  c.Set("toy_goal", 0.5);
  return c;
}

fs::path Fresh(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  return dir;
}

std::vector<float> Dataset(const std::string& file, const std::string& path, io::Shape shape) {
  return io::H5File::Open(file).Read<float>(path, shape);
}

TEST(LearnerInterface, ToyAlgorithmTrainsResumesAndEvaluatesWithNoEngineChange) {
  const fs::path full = Fresh("toy_full");
  ASSERT_EQ(Trainer(ToyRun(full), stdout).Run(), kExitDone);
  const std::string last = (full / "checkpoints" / "checkpoint-1200.h5").string();
  ASSERT_TRUE(fs::exists(last));

  // The checkpoint names the algorithm and holds its rows, read back by HDF5 alone.
  io::H5File f = io::H5File::Open(last);
  EXPECT_EQ(f.GetString("/", "algorithm"), "toy");
  EXPECT_FALSE(f.Exists("bsn"));
  EXPECT_EQ(f.GetString("policy", "network"), "a = tanh(weight [obs, 1])");
  const std::vector<float> count = f.Read<float>("obs_stats/count", {1});
  EXPECT_EQ(count[0], 1200.0f);
  EXPECT_EQ(f.Read<int64_t>("optimizer/policy/step", {})[0], 1100);  // steps - warmup
  const std::vector<float> w = f.Read<float>("policy/weight", {1, 5});
  const std::vector<float> mean = f.Read<float>("obs_stats/mean", {4});
  // It learned: the action at the mean observation is near the goal.
  float z = w[4];
  for (int i = 0; i < 4; ++i) z += w[i] * mean[i];
  EXPECT_NEAR(std::tanh(z), 0.5f, 0.05f);

  // The metrics carry its column.
  std::ifstream metrics(full / "metrics.csv");
  std::string header;
  std::getline(metrics, header);
  EXPECT_NE(header.find(",eval_max,toy_loss,updates_per_s"), std::string::npos) << header;

  // Cut the run back to its checkpoint at 600 steps and resume: the end equals the
  // uninterrupted run's, bit for bit.
  const fs::path cut = Fresh("toy_cut");
  ASSERT_EQ(Trainer(ToyRun(cut), stdout).Run(), kExitDone);
  for (const char* step : {"900", "1200"}) {
    fs::remove(cut / "checkpoints" / (std::string("checkpoint-") + step + ".h5"));
  }
  ASSERT_EQ(Trainer::Resume(cut.string(), stdout), kExitDone);
  const std::string resumed = (cut / "checkpoints" / "checkpoint-1200.h5").string();
  for (const auto& [path, shape] : std::vector<std::pair<std::string, io::Shape>>{
           {"policy/weight", {1, 5}},
           {"policy_target/weight", {1, 5}},
           {"optimizer/policy/m/weight", {1, 5}},
           {"optimizer/policy/v/weight", {1, 5}},
           {"obs_stats/mean", {4}}}) {
    EXPECT_EQ(Dataset(resumed, path, shape), Dataset(last, path, shape)) << path;
  }

  // `bsac eval` and `bsac rollout`'s loader rebuild it from the checkpoint alone.
  const EvalResult r = EvaluateCheckpoint(last, 2, "", 0, 1);
  EXPECT_EQ(r.returns.size(), 2u);
  LoadedPolicy p = LoadPolicy(last, "", 0, 1);
  EXPECT_EQ(p.learner->algorithm(), "toy");
  EXPECT_EQ(static_cast<ToyLearner&>(*p.learner).weights(), w);
}

TEST(LearnerInterface, CheckpointOfAnotherAlgorithmIsRefused) {
  const fs::path dir = Fresh("toy_other");
  RunConfig c = ToyRun(dir);
  c.steps = 300;
  ASSERT_EQ(Trainer(c, stdout).Run(), kExitDone);
  algo::LearnerContext ctx;
  ctx.obs_size = 4;
  ctx.action_size = 1;
  ctx.action_scale = {3.0f};
  ctx.num_envs = 1;
  ctx.structure_toml = "";
  RunConfig b;
  b.Set("bsn", std::string("sac"));
  auto bsac = algo::FindAlgorithm("bsac").create(b.learner(), ctx);
  try {
    LoadCheckpoint((dir / "checkpoints" / "checkpoint-300.h5").string(), *bsac, nullptr);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("algorithm 'toy'; this one is 'bsac'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace bsac::engine
