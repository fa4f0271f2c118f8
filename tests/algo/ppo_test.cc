#include "algo/ppo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "algo/mlp.h"
#include "algo/registry.h"
#include "algo/running_stats.h"
#include "kernels/rng.h"
#include "tests/support/numeric.h"
#include "tests/support/reference_file.h"

namespace bsac::algo {
namespace {

using bsac::testing::WorstRelativeToReference;

struct Reference {
  int obs_size = 0, action_size = 0, hidden = 0, envs = 0, steps = 0, epochs = 0, minibatches = 0;
  std::map<std::string, std::vector<double>> tensors;
  const std::vector<double>& operator[](const std::string& name) const {
    const auto it = tensors.find(name);
    if (it == tensors.end()) throw std::runtime_error("reference lacks " + name);
    return it->second;
  }
};

Reference ReadReference() {
  const std::string path = std::string(BSAC_SOURCE_DIR) + "/tests/algo/ppo_update_reference.txt";
  auto cases = bsac::testing::ReadReferenceFile(path, "ppo-update-reference v1", 7);
  if (cases.size() != 1) throw std::runtime_error(path + ": expected one case");
  const auto& f = cases[0].fields;
  Reference r;
  int* fields[] = {&r.obs_size, &r.action_size, &r.hidden, &r.envs, &r.steps, &r.epochs,
                   &r.minibatches};
  for (size_t i = 0; i < f.size(); ++i) *fields[i] = std::stoi(f[i]);
  r.tensors = std::move(cases[0].tensors);
  return r;
}

void Load(kernels::ParamArena& arena, const Reference& r, const std::string& prefix) {
  for (int i = 0; i < static_cast<int>(arena.views().size()); ++i) {
    const auto& v = r[prefix + arena.views()[i].name];
    ASSERT_EQ(static_cast<int64_t>(v.size()), arena.views()[i].size) << arena.views()[i].name;
    std::copy(v.begin(), v.end(), arena.Param(i));
  }
}

void Fill(std::vector<float>& dst, const std::vector<double>& src) {
  ASSERT_EQ(dst.size(), src.size());
  std::copy(src.begin(), src.end(), dst.begin());
}

// Sets the learner's counters through its state arrays, as a checkpoint load does.
void SetCounter(PpoLearner& l, const std::string& path, int64_t value) {
  for (auto& s : l.StateArrays()) {
    if (s.path == path) *s.i64 = value;
  }
}

// GAE and one iteration of 2 epochs x 2 minibatches against PyTorch in float64
// (tests/reference/ppo_update.py): advantages, returns, the last minibatch's losses and every
// parameter after four clipped Adam steps.
TEST(PpoReference, IterationMatchesPyTorch) {
  const Reference r = ReadReference();
  PpoConfig c;
  c.hidden = r.hidden;
  c.rollout_steps = r.envs * r.steps;
  c.epochs = r.epochs;
  c.minibatches = r.minibatches;
  c.entropy_coef = 0.01;
  c.lr = 1e-3;
  c.anneal_lr = false;
  c.normalize_observations = false;  // next_obs is taken as it is
  PpoLearner l(r.obs_size, std::vector<float>(r.action_size, 1.0f), c, r.envs);
  Load(l.actor_params(), r, "init/");
  Load(l.critic_params(), r, "init/");
  auto& ro = l.rollout();
  Fill(ro.obs, r["rollout/obs"]);
  Fill(ro.action, r["rollout/action"]);
  Fill(ro.reward, r["rollout/reward"]);
  Fill(ro.ended, r["rollout/ended"]);
  Fill(ro.value, r["rollout/value"]);
  Fill(ro.log_prob, r["rollout/log_prob"]);
  SetCounter(l, "rollout/filled", r.steps);
  std::vector<float> next_obs(r["rollout/next_obs"].begin(), r["rollout/next_obs"].end());
  std::vector<int64_t> order(r["order"].begin(), r["order"].end());

  l.Update(next_obs.data(), &order);

  EXPECT_LE(WorstRelativeToReference(ro.advantage.data(), r["advantage"]), 1.0);
  EXPECT_LE(WorstRelativeToReference(ro.returns.data(), r["returns"]), 1.0);
  const std::string last = std::to_string(r.epochs - 1) + std::to_string(r.minibatches - 1);
  EXPECT_NEAR(l.stats().policy_loss, r["loss/policy" + last][0], 1e-5);
  EXPECT_NEAR(l.stats().value_loss, r["loss/value" + last][0], 1e-5);
  EXPECT_EQ(l.updates(), r.epochs * r.minibatches);
  EXPECT_EQ(l.iterations(), 1);
  EXPECT_EQ(l.filled(), 0);
  for (auto* arena : {&l.actor_params(), &l.critic_params()}) {
    for (int i = 0; i < static_cast<int>(arena->views().size()); ++i) {
      const auto& view = arena->views()[i];
      const auto& want = r["after/" + view.name];
      // The step moved every tensor; the comparison is of the moved values.
      EXPECT_LE(WorstRelativeToReference(arena->Param(i), want), 1.0) << view.name;
    }
  }
}

// GAE by hand (gamma = lambda = 0.5, so that the arithmetic is exact): env 0 terminates at step
// 1 and is truncated at step 3 (its reward there already holds gamma V(final obs), added at
// collection); env 1 runs on and bootstraps from V(next obs) = 4.
TEST(PpoAdvantages, MatchAHandComputedEpisode) {
  PpoConfig c;
  c.rollout_steps = 8;
  c.minibatches = 2;
  c.gamma = 0.5;
  c.gae_lambda = 0.5;
  PpoLearner l(1, {1.0f}, c, 2);
  auto& ro = l.rollout();
  // Rows t * 2 + e.
  ro.reward = {1, 1, 2, 1, 3, 1, 4, 1};
  ro.value = {1, 0, 0, 0, 2, 0, 1, 0};
  ro.ended = {0, 0, 1, 0, 0, 0, 1, 0};
  const float next_value[2] = {10, 4};  // env 0's is not used: its episode ended
  l.ComputeAdvantages(next_value);
  // env 0: A3 = 4 - 1 = 3; A2 = (3 + 0.5 * 1 - 2) + 0.25 * 3 = 2.25; A1 = 2 - 0 = 2 (ended);
  //        A0 = (1 + 0.5 * 0 - 1) + 0.25 * 2 = 0.5.
  // env 1: A3 = 1 + 0.5 * 4 = 3; A2 = 1 + 0.25 * 3 = 1.75; A1 = 1 + 0.25 * 1.75 = 1.4375;
  //        A0 = 1 + 0.25 * 1.4375 = 1.359375.
  const std::vector<float> advantage = {0.5f, 1.359375f, 2, 1.4375f, 2.25f, 1.75f, 3, 3};
  EXPECT_EQ(ro.advantage, advantage);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(ro.returns[i], advantage[i] + ro.value[i]) << i;
}

// The running statistics after several batches equal the pooled mean and variance of every row
// together with the prior (count 1e-4, mean 0, var 1), computed directly.
TEST(RunningMeanStd, EqualsThePooledStatistics) {
  RunningMeanStd s(3);
  std::vector<std::vector<double>> rows;
  kernels::RandomStream rng(5, 0);
  for (int batch : {1, 4, 2, 7}) {
    std::vector<float> x(size_t(batch) * 3);
    for (auto& v : x) v = static_cast<float>(rng.Normal() * 2.0 + 1.0);
    s.Update(x.data(), batch);
    for (int b = 0; b < batch; ++b) rows.push_back({x[b * 3], x[b * 3 + 1], x[b * 3 + 2]});
  }
  const double prior = RunningMeanStd::kInitialCount, n = static_cast<double>(rows.size());
  EXPECT_DOUBLE_EQ(s.count(), prior + n);
  for (int j = 0; j < 3; ++j) {
    double sum = 0;
    for (const auto& row : rows) sum += row[j];
    const double mean = sum / (prior + n);  // the prior's mean is 0
    double m2 = prior * (1.0 + mean * mean);  // the prior's variance 1 and its offset
    for (const auto& row : rows) m2 += (row[j] - mean) * (row[j] - mean);
    EXPECT_NEAR(s.mean()[j], mean, 1e-12);
    EXPECT_NEAR(s.var()[j], m2 / (prior + n), 1e-12);
  }
}

// torch.nn.init.orthogonal_: orthonormal rows (wide) or columns (tall), times the gain.
TEST(OrthogonalMatrix, IsOrthogonalTimesTheGain) {
  for (auto [rows, cols] : {std::pair{4, 9}, std::pair{9, 4}, std::pair{6, 6}}) {
    const double gain = 1.7;
    const std::vector<float> w = OrthogonalMatrix(rows, cols, gain, 3, 11);
    const bool wide = rows <= cols;
    const int k = wide ? rows : cols, len = wide ? cols : rows;
    for (int p = 0; p < k; ++p) {
      for (int q = 0; q < k; ++q) {
        double dot = 0;
        for (int i = 0; i < len; ++i) {
          dot += wide ? double(w[p * cols + i]) * w[q * cols + i]
                      : double(w[i * cols + p]) * w[i * cols + q];
        }
        EXPECT_NEAR(dot, p == q ? gain * gain : 0.0, 1e-5) << rows << "x" << cols;
      }
    }
    EXPECT_EQ(OrthogonalMatrix(rows, cols, gain, 3, 11), w);  // seeded
    EXPECT_NE(OrthogonalMatrix(rows, cols, gain, 4, 11), w);
  }
}

// The MLP's backward against central differences of sum(out * weights) in double.
TEST(TanhMlp, BackwardMatchesFiniteDifferences) {
  const int in = 5, hidden = 7, out = 3, batch = 4;
  TanhMlp net(in, hidden, out);
  kernels::ParamArena arena;
  net.Declare(arena, "n/");
  arena.Allocate();
  net.Bind(arena, "n/");
  net.Initialize(arena, 9, 0, 1.0);
  const std::vector<float> noise = bsac::testing::RandomFloats(arena.size(), 2, -0.1f, 0.1f);
  for (int64_t i = 0; i < arena.size(); ++i) arena.data()[i] += noise[i];  // nonzero biases
  const std::vector<float> x = bsac::testing::RandomFloats(int64_t{batch} * in, 3);
  const std::vector<float> wout = bsac::testing::RandomFloats(int64_t{out} * batch, 4);
  TanhMlp::Workspace ws;
  net.PrepareWorkspace(ws, batch);
  const auto loss = [&](const std::vector<double>& p) {
    std::vector<float> pf(p.begin(), p.end());
    net.Forward(pf.data(), x.data(), ws);
    double s = 0;
    for (int i = 0; i < out * batch; ++i) s += double(ws.out[i]) * wout[i];
    return s;
  };
  std::vector<double> p(arena.data(), arena.data() + arena.size());
  const std::vector<double> fd = bsac::testing::CentralDifferences(loss, p, 1e-2);
  net.Forward(arena.data(), x.data(), ws);
  std::copy(wout.begin(), wout.end(), ws.dout.begin());
  arena.ZeroGrad();
  net.Backward(arena.data(), arena.grad(), x.data(), ws);
  for (const auto& v : arena.views()) {
    for (int64_t i = v.offset; i < v.offset + v.size; ++i) {
      EXPECT_NEAR(arena.grad()[i], fd[i], 2e-3 + 2e-3 * std::abs(fd[i])) << v.name << " " << i;
    }
  }
}

// Collection: observations counted once each, rewards scaled by the running std of the
// discounted return, a truncation's final value added, the rollout rows and the update due
// exactly when T steps per env are stored.
TEST(PpoCollection, StoresScalesAndBootstrapsAsSpecified) {
  PpoConfig c;
  c.rollout_steps = 6;
  c.minibatches = 3;
  c.epochs = 1;
  c.hidden = 8;
  const int o = 3, a = 2, e = 2;
  PpoLearner l(o, {1.0f, 0.5f}, c, e);
  std::vector<float> obs = {0.1f, 0.2f, 0.3f, -1.0f, 0.5f, 2.0f}, action(size_t(e) * a);
  std::vector<float> final_obs(size_t(e) * o, 0.0f), next(obs.size());
  std::vector<double> returns(e, 0.0), ret_rows;
  RunningMeanStd ret(1), ob(o);
  ob.Update(obs.data(), e);
  int64_t step = 0;
  for (int t = 0; t < 3; ++t) {
    l.Explore(obs.data(), e, step, action.data());
    for (int k = 0; k < e * a; ++k) EXPECT_LE(std::abs(action[k]), 1.0f);
    // The stored sample u, clipped and divided by the half range, is the env action.
    for (int k = 0; k < e * a; ++k) {
      const float u = l.rollout().action[(t * e) * a + k];
      EXPECT_FLOAT_EQ(action[k], std::clamp(u / (k % a == 0 ? 1.0f : 0.5f), -1.0f, 1.0f));
    }
    const double reward[2] = {1.0 + t, -0.5 * t};
    const uint8_t terminated[2] = {0, 0}, truncated[2] = {0, uint8_t(t == 1)};
    for (int k = 0; k < e * o; ++k) {
      next[k] = obs[k] + 0.25f * (t + 1);
      final_obs[k] = 7.0f;
    }
    // What the learner must have computed for env 1's truncation: V of the normalised final obs
    // under the statistics before this step's observations are counted.
    std::vector<float> fx(o), v(1);
    l.NormalizeObservations(final_obs.data() + o, 1, fx.data());
    l.Values(fx.data(), 1, v.data());
    Transitions tr;
    tr.obs = obs.data();
    tr.action = action.data();
    tr.reward = reward;
    tr.terminated = terminated;
    tr.truncated = truncated;
    tr.final_obs = final_obs.data();
    tr.next_obs = next.data();
    l.Observe(tr);
    for (int k = 0; k < e; ++k) returns[k] = returns[k] * c.gamma + reward[k];
    ret.Update(returns.data(), e);
    for (int k = 0; k < e; ++k) {
      double want = std::clamp(reward[k] / std::sqrt(ret.var()[0] + 1e-8), -10.0, 10.0);
      if (truncated[k]) want += c.gamma * v[0];
      EXPECT_NEAR(l.rollout().reward[t * e + k], want, 1e-5) << t << " " << k;
      EXPECT_EQ(l.rollout().ended[t * e + k], truncated[k] ? 1.0f : 0.0f);
      if (truncated[k]) returns[k] = 0;
    }
    ob.Update(next.data(), e);
    obs = next;
    step += e;
    if (t < 2) {
      l.Learn(step);
      EXPECT_EQ(l.updates(), 0);
      EXPECT_EQ(l.filled(), t + 1);
    }
  }
  EXPECT_DOUBLE_EQ(l.obs_stats().count(), ob.count());
  for (int j = 0; j < o; ++j) {
    EXPECT_DOUBLE_EQ(l.obs_stats().mean()[j], ob.mean()[j]);
    EXPECT_DOUBLE_EQ(l.obs_stats().var()[j], ob.var()[j]);
  }
  EXPECT_DOUBLE_EQ(l.return_stats().var()[0], ret.var()[0]);
  l.Learn(step);
  EXPECT_EQ(l.updates(), 3);  // 1 epoch x 3 minibatches
  EXPECT_EQ(l.filled(), 0);
  EXPECT_TRUE(std::isfinite(l.stats().policy_loss));
}

TEST(PpoSettings, RefusesRolloutsThatDoNotSplit) {
  const Algorithm& ppo = FindAlgorithm("ppo");
  auto s = ppo.defaults();
  LearnerContext ctx;
  ctx.obs_size = 11;
  ctx.action_size = 3;
  ctx.action_scale = {1, 1, 1};
  ctx.num_envs = 3;  // 2048 is not a multiple of 3
  try {
    ppo.check(*s, ctx);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("multiple of envs"), std::string::npos) << e.what();
  }
  s->Set("minibatches", int64_t{3}, "test");
  EXPECT_THROW(s->Validate(), std::invalid_argument);  // 2048 / 3 does not divide
}

}  // namespace
}  // namespace bsac::algo
