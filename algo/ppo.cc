#include "algo/ppo.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "algo/registry.h"
#include "kernels/loss.h"
#include "kernels/rng.h"

namespace bsac::algo {
namespace {

constexpr double kNormEpsilon = 1e-8;  // gym's NormalizeObservation / NormalizeReward
constexpr double kHalfLog2Pi = 0.91893853320467274178;

std::string Fmt(double v) { return FormatSetting(SettingValue(v)); }

// log N(u; mean, exp(log_std)^2) of one coordinate, in double.
double LogDensity(double u, double mean, double log_std) {
  const double z = (u - mean) * std::exp(-log_std);
  return -0.5 * z * z - log_std - kHalfLog2Pi;
}

int64_t Covered(const kernels::ParamArena& arena) {
  int64_t n = 0;
  for (const auto& v : arena.views()) n += v.size;
  return n;
}

std::string CheckFinite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return "holds NaN or infinity";
  }
  return "";
}

}  // namespace

const SettingsTable<PpoConfig>& PpoSettingsTable() {
  using C = PpoConfig;
  static const SettingsTable<C> table = [] {
    SettingsTable<C> t;
    t.Add("rollout_steps", &C::rollout_steps,
          "env steps per iteration, all envs together (a multiple of envs and of minibatches)",
          Positive<int64_t>())
        .Add("epochs", &C::epochs, "passes over each rollout", Positive<int>())
        .Add("minibatches", &C::minibatches, "minibatches per epoch", Positive<int>())
        .Add("gamma", &C::gamma, "discount", InRange(0.0, 1.0))
        .Add("gae_lambda", &C::gae_lambda, "GAE lambda", InRange(0.0, 1.0))
        .Add("clip_range", &C::clip_range, "clip of the probability ratio (and of the value change)",
             Positive<double>())
        .Add("clip_value_loss", &C::clip_value_loss,
             "clip the value loss as the policy's (CleanRL: true; SB3: false)")
        .Add("value_coef", &C::value_coef, "weight of the value loss", AtLeast(0.0))
        .Add("entropy_coef", &C::entropy_coef, "weight of the entropy bonus", AtLeast(0.0))
        .Add("max_grad_norm", &C::max_grad_norm,
             "clip of the global gradient norm of both networks (0: none)", AtLeast(0.0))
        .Add("lr", &C::lr, "Adam learning rate (of the first iteration, with anneal_lr)",
             Positive<double>())
        .Add("anneal_lr", &C::anneal_lr,
             "anneal the learning rate linearly to 0 over the run's steps")
        .Add("adam_eps", &C::adam_eps, "Adam epsilon", Positive<double>())
        .Add("hidden", &C::hidden, "hidden width of the policy and value networks",
             Positive<int>())
        .Add("init_log_std", &C::init_log_std, "initial log standard deviation of the policy")
        .Add("normalize_advantages", &C::normalize_advantages,
             "normalise advantages within each minibatch")
        .Add("normalize_observations", &C::normalize_observations,
             "running observation normalisation (saved in checkpoints)")
        .Add("obs_clip", &C::obs_clip, "clip of the normalised observations", Positive<double>())
        .Add("normalize_rewards", &C::normalize_rewards,
             "scale rewards by the running std of the discounted return")
        .Add("reward_clip", &C::reward_clip, "clip of the scaled rewards", Positive<double>())
        .Add("target_kl", &C::target_kl,
             "stop an iteration's epochs once the approximate KL exceeds it (0: never)",
             AtLeast(0.0))
        .Check([](const C& c) {
          if (c.rollout_steps % c.minibatches != 0) {
            return std::string("rollout_steps must be a multiple of minibatches");
          }
          if (c.normalize_advantages && c.rollout_steps / c.minibatches < 2) {
            return std::string("minibatches of one sample cannot normalise advantages; use "
                               "fewer minibatches or normalize_advantages = false");
          }
          return std::string();
        });
    return t;
  }();
  return table;
}

Algorithm PpoAlgorithm() {
  Algorithm a;
  a.name = "ppo";
  a.summary = "PPO (clipped objective, GAE, observation and reward normalisation; CleanRL's "
              "MuJoCo defaults)";
  a.defaults = [] { return PpoSettingsTable().Make(); };
  a.label = [](const Settings&) { return std::string("ppo"); };
  a.check = [](const Settings& s, const LearnerContext& ctx) {
    const PpoConfig& c = SettingsOf<PpoConfig>(s);
    if (ctx.num_envs > 0 && c.rollout_steps % ctx.num_envs != 0) {
      throw std::invalid_argument("configuration: rollout_steps (" +
                                  std::to_string(c.rollout_steps) + ") must be a multiple of envs (" +
                                  std::to_string(ctx.num_envs) + ")");
    }
  };
  a.create = [](const Settings& s, const LearnerContext& ctx) -> std::unique_ptr<Learner> {
    PpoConfig c = SettingsOf<PpoConfig>(s);
    c.seed = ctx.seed;
    c.total_steps = ctx.total_steps;
    return std::make_unique<PpoLearner>(ctx.obs_size, ctx.action_scale, c, ctx.num_envs);
  };
  a.budget_bound = [](const Settings& s) {
    return SettingsOf<PpoConfig>(s).anneal_lr
               ? std::string("with anneal_lr the learning rate falls to 0 over the run's planned "
                             "steps, so another budget changes every update already made")
               : std::string();
  };
  return a;
}

PpoLearner::PpoLearner(int obs_size, std::vector<float> action_scale, PpoConfig config,
                       int num_envs)
    : config_(std::move(config)),
      obs_size_(obs_size),
      action_size_(static_cast<int>(action_scale.size())),
      num_envs_(num_envs),
      action_scale_(std::move(action_scale)),
      actor_(obs_size, config_.hidden, action_size_),
      critic_(obs_size, config_.hidden, 1),
      obs_stats_(obs_size),
      return_stats_(1) {
  if (num_envs_ > 0) {
    if (config_.rollout_steps % num_envs_ != 0) {
      throw std::invalid_argument("PPO: rollout_steps must be a multiple of envs");
    }
    steps_per_env_ = static_cast<int>(config_.rollout_steps / num_envs_);
  }
  actor_.Declare(actor_params_, "actor/");
  log_std_ = actor_params_.Add("actor/log_std", {action_size_});
  actor_params_.Allocate();
  actor_.Bind(actor_params_, "actor/");
  actor_.Initialize(actor_params_, config_.seed,
                    streams::Stream(streams::Purpose::kPpoActorInit, 0), 0.01);
  std::fill_n(actor_params_.Param(log_std_), action_size_, static_cast<float>(config_.init_log_std));
  critic_.Declare(critic_params_, "critic/");
  critic_params_.Allocate();
  critic_.Bind(critic_params_, "critic/");
  critic_.Initialize(critic_params_, config_.seed,
                     streams::Stream(streams::Purpose::kPpoCriticInit, 0), 1.0);
  const kernels::AdamConfig adam{config_.lr, 0.9, 0.999, config_.adam_eps, 0.0};
  actor_opt_ = kernels::Adam(actor_params_.size(), adam);
  critic_opt_ = kernels::Adam(critic_params_.size(), adam);
  settings_ = PpoSettingsTable().Make(config_);
  settings_->MarkAllGiven();
  if (num_envs_ > 0) {
    const size_t n = static_cast<size_t>(config_.rollout_steps);
    rollout_.obs.assign(n * obs_size_, 0.0f);
    rollout_.action.assign(n * action_size_, 0.0f);
    for (auto* v : {&rollout_.log_prob, &rollout_.value, &rollout_.reward, &rollout_.ended,
                    &rollout_.advantage, &rollout_.returns}) {
      v->assign(n, 0.0f);
    }
    returns_.assign(num_envs_, 0.0);
    next_obs_.assign(size_t(num_envs_) * obs_size_, 0.0f);
  }
}

PpoLearner::~PpoLearner() = default;

std::string PpoLearner::Summary() const {
  return "PPO, 2 x " + std::to_string(config_.hidden) + " tanh policy and value, rollouts of " +
         std::to_string(config_.rollout_steps) + " steps, " + std::to_string(config_.epochs) +
         " epochs x " + std::to_string(config_.minibatches) + " minibatches";
}

void PpoLearner::NormalizeObservations(const float* obs, int count, float* x) const {
  const int64_t n = int64_t{count} * obs_size_;
  if (!config_.normalize_observations) {
    std::copy_n(obs, n, x);
    return;
  }
  const double clip = config_.obs_clip;
  const auto& mean = obs_stats_.mean();
  const auto& var = obs_stats_.var();
  for (int r = 0; r < count; ++r) {
    for (int j = 0; j < obs_size_; ++j) {
      const int64_t i = int64_t{r} * obs_size_ + j;
      const double z = (obs[i] - mean[j]) / std::sqrt(var[j] + kNormEpsilon);
      x[i] = static_cast<float>(std::clamp(z, -clip, clip));
    }
  }
}

void PpoLearner::PolicyMean(const float* x, int count, float* mean) {
  if (actor_ws_.batch != count) actor_.PrepareWorkspace(actor_ws_, count);
  actor_.Forward(actor_params_.data(), x, actor_ws_);
  for (int d = 0; d < action_size_; ++d) {
    for (int e = 0; e < count; ++e) mean[int64_t{e} * action_size_ + d] = actor_ws_.out[int64_t{d} * count + e];
  }
}

void PpoLearner::Values(const float* x, int count, float* value) {
  if (critic_ws_.batch != count) critic_.PrepareWorkspace(critic_ws_, count);
  critic_.Forward(critic_params_.data(), x, critic_ws_);
  std::copy_n(critic_ws_.out.data(), count, value);
}

void PpoLearner::Act(const float* obs, int count, bool deterministic, uint64_t stream,
                     float* action) {
  const int a = action_size_;
  x_.resize(size_t(count) * obs_size_);
  mean_.resize(size_t(count) * a);
  NormalizeObservations(obs, count, x_.data());
  PolicyMean(x_.data(), count, mean_.data());
  if (!deterministic) {
    noise_.resize(mean_.size());
    kernels::FillNormal(noise_.data(), int64_t{count} * a, config_.seed, stream);
  }
  const float* log_std = actor_params_.Param(log_std_);
  for (int64_t i = 0; i < int64_t{count} * a; ++i) {
    const int d = static_cast<int>(i % a);
    float u = mean_[i];
    if (!deterministic) u += std::exp(log_std[d]) * noise_[i];
    action[i] = std::clamp(u / action_scale_[d], -1.0f, 1.0f);
  }
}

void PpoLearner::Explore(const float* obs, int count, int64_t step, float* action) {
  if (num_envs_ == 0 || count != num_envs_) {
    throw std::logic_error("PPO: Explore needs the learner's " + std::to_string(num_envs_) +
                           " envs");
  }
  if (filled_ >= steps_per_env_) throw std::logic_error("PPO: the rollout is full; Learn first");
  // The first observations of the run; every later one is counted when Observe receives it.
  if (step == 0 && config_.normalize_observations) obs_stats_.Update(obs, count);
  const int a = action_size_;
  const int64_t row0 = filled_ * num_envs_;
  float* x = rollout_.obs.data() + row0 * obs_size_;
  NormalizeObservations(obs, count, x);
  mean_.resize(size_t(count) * a);
  noise_.resize(mean_.size());
  PolicyMean(x, count, mean_.data());
  Values(x, count, rollout_.value.data() + row0);
  kernels::FillNormal(noise_.data(), int64_t{count} * a, config_.seed,
                      ExplorationStream(step));
  const float* log_std = actor_params_.Param(log_std_);
  for (int e = 0; e < count; ++e) {
    double log_prob = 0;
    for (int d = 0; d < a; ++d) {
      const int64_t i = int64_t{e} * a + d;
      const float u = mean_[i] + std::exp(log_std[d]) * noise_[i];
      rollout_.action[(row0 + e) * a + d] = u;
      log_prob += LogDensity(u, mean_[i], log_std[d]);
      action[i] = std::clamp(u / action_scale_[d], -1.0f, 1.0f);
    }
    rollout_.log_prob[row0 + e] = static_cast<float>(log_prob);
  }
}

void PpoLearner::Observe(const Transitions& t) {
  if (num_envs_ == 0 || filled_ >= steps_per_env_) {
    throw std::logic_error("PPO: Observe without a matching Explore");
  }
  if (t.next_obs == nullptr) throw std::logic_error("PPO: Observe needs next_obs");
  const int n = num_envs_;
  const int64_t row0 = filled_ * n;
  std::vector<double>& reward = reward_;
  reward.assign(t.reward, t.reward + n);
  if (config_.normalize_rewards) {
    for (int e = 0; e < n; ++e) returns_[e] = returns_[e] * config_.gamma + t.reward[e];
    return_stats_.Update(returns_.data(), n);
    const double scale = std::sqrt(return_stats_.var()[0] + kNormEpsilon);
    for (int e = 0; e < n; ++e) {
      reward[e] = std::clamp(reward[e] / scale, -config_.reward_clip, config_.reward_clip);
    }
  }
  for (int e = 0; e < n; ++e) {
    // A time limit is not an end of the task: its true final observation bootstraps.
    if (t.truncated[e] && !t.terminated[e]) {
      x_.resize(obs_size_);
      float v = 0;
      NormalizeObservations(t.final_obs + int64_t{e} * obs_size_, 1, x_.data());
      Values(x_.data(), 1, &v);
      reward[e] += config_.gamma * v;
    }
    const bool ended = t.terminated[e] || t.truncated[e];
    if (ended) returns_[e] = 0.0;
    rollout_.reward[row0 + e] = static_cast<float>(reward[e]);
    rollout_.ended[row0 + e] = ended ? 1.0f : 0.0f;
  }
  std::copy_n(t.next_obs, size_t(n) * obs_size_, next_obs_.data());
  if (config_.normalize_observations) obs_stats_.Update(t.next_obs, n);
  ++filled_;
}

void PpoLearner::Learn(int64_t) {
  if (num_envs_ > 0 && filled_ == steps_per_env_) Update(next_obs_.data());
}

void PpoLearner::ComputeAdvantages(const float* next_value) {
  const int n = num_envs_, steps = steps_per_env_;
  const double gamma = config_.gamma, lambda = config_.gae_lambda;
  for (int e = 0; e < n; ++e) {
    double last = 0;
    for (int t = steps - 1; t >= 0; --t) {
      const int64_t i = int64_t{t} * n + e;
      const double nonterminal = 1.0 - rollout_.ended[i];
      const double next = t == steps - 1 ? next_value[e] : rollout_.value[i + n];
      const double delta = rollout_.reward[i] + gamma * next * nonterminal - rollout_.value[i];
      last = delta + gamma * lambda * nonterminal * last;
      rollout_.advantage[i] = static_cast<float>(last);
      rollout_.returns[i] = static_cast<float>(last + rollout_.value[i]);
    }
  }
}

void PpoLearner::ScheduleLearningRate() {
  double lr = config_.lr;
  if (config_.anneal_lr && config_.total_steps > 0) {
    const int64_t planned = std::max<int64_t>(1, config_.total_steps / config_.rollout_steps);
    lr *= std::max(0.0, 1.0 - static_cast<double>(iterations_) / planned);
  }
  actor_opt_.set_lr(lr);
  critic_opt_.set_lr(lr);
  last_.learning_rate = lr;
}

void PpoLearner::Update(const float* next_obs, const std::vector<int64_t>* order) {
  if (num_envs_ == 0 || filled_ != steps_per_env_) {
    throw std::logic_error("PPO: Update needs a full rollout");
  }
  const int n = num_envs_;
  const int64_t total = config_.rollout_steps;
  if (order != nullptr && static_cast<int64_t>(order->size()) != config_.epochs * total) {
    throw std::invalid_argument("PPO: order must hold epochs x rollout_steps indices");
  }
  x_.resize(size_t(n) * obs_size_);
  value_.resize(n);
  NormalizeObservations(next_obs, n, x_.data());
  Values(x_.data(), n, value_.data());
  ComputeAdvantages(value_.data());
  ScheduleLearningRate();

  const int size = static_cast<int>(total / config_.minibatches);
  std::vector<int64_t> perm(static_cast<size_t>(total));
  std::iota(perm.begin(), perm.end(), int64_t{0});
  kernels::RandomStream rng(config_.seed, streams::Stream(streams::Purpose::kPpoShuffle,
                                                          static_cast<uint64_t>(iterations_)));
  double clipped_sum = 0, kl = 0;
  int64_t steps = 0;
  for (int epoch = 0; epoch < config_.epochs; ++epoch) {
    if (order != nullptr) {
      std::copy_n(order->begin() + epoch * total, total, perm.begin());
    } else {
      for (int64_t i = total - 1; i > 0; --i) {
        const auto j = static_cast<int64_t>(rng.Uniform() * static_cast<double>(i + 1));
        std::swap(perm[i], perm[std::min(j, i)]);
      }
    }
    for (int m = 0; m < config_.minibatches; ++m) {
      double clipped = 0;
      Minibatch(perm.data() + int64_t{m} * size, size, &kl, &clipped);
      clipped_sum += clipped;
      ++steps;
      ++updates_;
    }
    if (config_.target_kl > 0 && kl > config_.target_kl) break;
  }
  last_.approx_kl = kl;
  last_.clip_fraction = clipped_sum / static_cast<double>(steps);
  // Explained variance of the rollout's values (numpy's population variances).
  double my = 0, md = 0;
  for (int64_t i = 0; i < total; ++i) {
    my += rollout_.returns[i];
    md += rollout_.returns[i] - rollout_.value[i];
  }
  my /= total;
  md /= total;
  double vy = 0, vd = 0;
  for (int64_t i = 0; i < total; ++i) {
    const double y = rollout_.returns[i] - my;
    const double d = rollout_.returns[i] - rollout_.value[i] - md;
    vy += y * y;
    vd += d * d;
  }
  last_.explained_variance = vy == 0 ? NAN : 1.0 - vd / vy;
  double std_sum = 0;
  for (int d = 0; d < action_size_; ++d) std_sum += std::exp(actor_params_.Param(log_std_)[d]);
  last_.action_std = std_sum / action_size_;
  filled_ = 0;
  ++iterations_;
}

void PpoLearner::Minibatch(const int64_t* index, int size, double* kl, double* clipped) {
  const int o = obs_size_, a = action_size_;
  mb_obs_.resize(size_t(size) * o);
  mb_action_.resize(size_t(size) * a);
  for (int b = 0; b < size; ++b) {
    std::copy_n(rollout_.obs.data() + index[b] * o, o, mb_obs_.data() + int64_t{b} * o);
    std::copy_n(rollout_.action.data() + index[b] * a, a, mb_action_.data() + int64_t{b} * a);
  }
  if (mb_actor_ws_.batch != size) {
    actor_.PrepareWorkspace(mb_actor_ws_, size);
    critic_.PrepareWorkspace(mb_critic_ws_, size);
  }
  TanhMlp::Workspace& aw = mb_actor_ws_;
  TanhMlp::Workspace& cw = mb_critic_ws_;
  actor_.Forward(actor_params_.data(), mb_obs_.data(), aw);
  critic_.Forward(critic_params_.data(), mb_obs_.data(), cw);

  double adv_mean = 0, adv_std = 1;
  if (config_.normalize_advantages) {
    for (int b = 0; b < size; ++b) adv_mean += rollout_.advantage[index[b]];
    adv_mean /= size;
    double ss = 0;
    for (int b = 0; b < size; ++b) {
      const double d = rollout_.advantage[index[b]] - adv_mean;
      ss += d * d;
    }
    adv_std = std::sqrt(ss / (size - 1)) + 1e-8;  // torch's unbiased std
  }
  const float* log_std = actor_params_.Param(log_std_);
  std::vector<double>& dlog_std = dlog_std_;
  dlog_std.assign(a, 0.0);
  const double c = config_.clip_range, inv = 1.0 / size;
  double pg_sum = 0, v_sum = 0, kl_sum = 0, clip_count = 0;
  for (int b = 0; b < size; ++b) {
    const int64_t i = index[b];
    double log_prob = 0;
    for (int d = 0; d < a; ++d) {
      log_prob += LogDensity(mb_action_[int64_t{b} * a + d], aw.out[int64_t{d} * size + b], log_std[d]);
    }
    const double log_ratio = log_prob - rollout_.log_prob[i];
    const double ratio = std::exp(log_ratio);
    kl_sum += (ratio - 1) - log_ratio;
    clip_count += std::abs(ratio - 1) > c ? 1 : 0;
    const double adv = (rollout_.advantage[i] - adv_mean) / adv_std;
    // max(-A r, -A clip(r)) and its derivative in r as autograd takes it (ties split evenly;
    // the clamp passes gradient only inside its range).
    const double pg1 = -adv * ratio, pg2 = -adv * std::clamp(ratio, 1 - c, 1 + c);
    const double inside = ratio >= 1 - c && ratio <= 1 + c ? 1.0 : 0.0;
    pg_sum += std::max(pg1, pg2);
    const double g1 = -adv, g2 = -adv * inside;
    const double g_ratio = pg1 > pg2 ? g1 : pg1 < pg2 ? g2 : 0.5 * (g1 + g2);
    const double g_log_prob = g_ratio * ratio * inv;
    for (int d = 0; d < a; ++d) {
      const double var = std::exp(2.0 * log_std[d]);
      const double diff = mb_action_[int64_t{b} * a + d] - aw.out[int64_t{d} * size + b];
      aw.dout[int64_t{d} * size + b] = static_cast<float>(g_log_prob * diff / var);
      dlog_std[d] += g_log_prob * (diff * diff / var - 1.0);
    }
    // Value loss 0.5 max((V - R)^2, (V_old + clip(V - V_old) - R)^2).
    const double v = cw.out[b], ret = rollout_.returns[i], v_old = rollout_.value[i];
    const double un = (v - ret) * (v - ret), g_un = 2 * (v - ret);
    double loss = un, g = g_un;
    if (config_.clip_value_loss) {
      const double vc = v_old + std::clamp(v - v_old, -c, c);
      const double cl = (vc - ret) * (vc - ret);
      const double g_cl = std::abs(v - v_old) <= c ? 2 * (vc - ret) : 0.0;
      loss = std::max(un, cl);
      g = un > cl ? g_un : un < cl ? g_cl : 0.5 * (g_un + g_cl);
    }
    v_sum += loss;
    cw.dout[b] = static_cast<float>(config_.value_coef * 0.5 * g * inv);
  }
  double entropy = 0;
  for (int d = 0; d < a; ++d) {
    entropy += 0.5 + kHalfLog2Pi + log_std[d];
    dlog_std[d] -= config_.entropy_coef;  // d/dlog_std of -coef mean(entropy)
  }
  actor_.Backward(actor_params_.data(), actor_params_.grad(), mb_obs_.data(), aw);
  critic_.Backward(critic_params_.data(), critic_params_.grad(), mb_obs_.data(), cw);
  float* g_log_std = actor_params_.Grad(log_std_);
  for (int d = 0; d < a; ++d) g_log_std[d] += static_cast<float>(dlog_std[d]);

  if (config_.max_grad_norm > 0) {
    // One norm over both networks, as torch.nn.utils.clip_grad_norm_ over all parameters.
    const double norm = std::sqrt(kernels::SquaredNorm(actor_params_.grad(), actor_params_.size()) +
                                  kernels::SquaredNorm(critic_params_.grad(), critic_params_.size()));
    const double coef = config_.max_grad_norm / (norm + 1e-6);
    if (coef < 1.0) {
      const float f = static_cast<float>(coef);
      for (auto* arena : {&actor_params_, &critic_params_}) {
        float* g = arena->grad();
        for (int64_t k = 0; k < arena->size(); ++k) g[k] *= f;
      }
    }
  }
  actor_opt_.Step(actor_params_.data(), actor_params_.grad());
  critic_opt_.Step(critic_params_.data(), critic_params_.grad());
  actor_params_.ZeroGrad();
  critic_params_.ZeroGrad();

  last_.policy_loss = pg_sum * inv;
  last_.value_loss = 0.5 * v_sum * inv;
  last_.entropy = entropy;
  *kl = kl_sum * inv;
  *clipped = clip_count * inv;
}

std::vector<MetricColumn> PpoLearner::MetricColumns() const {
  return {{"policy_loss", true},      {"value_loss", true},        {"entropy", false},
          {"approx_kl", false},       {"clip_fraction", false},    {"explained_variance", false},
          {"learning_rate", false},   {"action_std", false}};
}

std::vector<double> PpoLearner::Metrics() const {
  const PpoStats& s = last_;
  return {s.policy_loss, s.value_loss,         s.entropy,       s.approx_kl,
          s.clip_fraction, s.explained_variance, s.learning_rate, s.action_std};
}

void PpoLearner::SetMetrics(const std::vector<double>& v) {
  if (v.size() != 8) throw std::invalid_argument("PPO metrics: 8 values expected");
  last_ = {v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]};
}

std::vector<NetworkRow> PpoLearner::Networks() {
  const std::string obs_text =
      config_.normalize_observations
          ? "x = clip((obs - /obs_normalizer/mean) / sqrt(/obs_normalizer/var + 1e-8), -" +
                Fmt(config_.obs_clip) + ", " + Fmt(config_.obs_clip) + ")"
          : std::string("x = obs");
  NetworkRow actor;
  actor.name = "actor";
  actor.params = actor_params_.data();
  actor.size = actor_params_.size();
  actor.tensors = TanhMlp::ReadableTensors(actor_params_, "actor/");
  actor.covered = Covered(actor_params_);
  actor.optimizer = &actor_opt_;
  actor.attributes = actor_.Describe();
  actor.attributes.push_back({"", "hidden", int64_t{config_.hidden}});
  actor.attributes.push_back({"", "obs_size", int64_t{obs_size_}});
  actor.attributes.push_back({"", "action_size", int64_t{action_size_}});
  actor.attributes.push_back(
      {"", "policy",
       obs_text + "; mean = out(tanh(layer1(tanh(layer0(x))))); u ~ N(mean, exp(log_std)^2) in "
                  "env units about the middle of the bounds (deterministic: u = mean); env action "
                  "= clip((low + high) / 2 + u, low, high)"});
  NetworkRow critic;
  critic.name = "critic";
  critic.params = critic_params_.data();
  critic.size = critic_params_.size();
  critic.tensors = TanhMlp::ReadableTensors(critic_params_, "critic/");
  critic.covered = Covered(critic_params_);
  critic.optimizer = &critic_opt_;
  critic.attributes = critic_.Describe();
  critic.attributes.push_back(
      {"", "network", std::string("state value of the scaled rewards: v = out(tanh(layer1(tanh(layer0(x))))), x "
                                  "the policy's normalised observation")});
  return {actor, critic};
}

std::vector<FileAttribute> PpoLearner::Attributes() const {
  return {
      {"obs_normalizer", "enabled", int64_t{config_.normalize_observations}},
      {"obs_normalizer", "epsilon", kNormEpsilon},
      {"obs_normalizer", "clip", config_.obs_clip},
      {"obs_normalizer", "formula",
       std::string("x = clip((obs - mean) / sqrt(var + epsilon), -clip, clip) when enabled; "
                   "mean, var and count are gym's RunningMeanStd of every observation the "
                   "training envs returned")},
      {"return_normalizer", "enabled", int64_t{config_.normalize_rewards}},
      {"return_normalizer", "epsilon", kNormEpsilon},
      {"return_normalizer", "clip", config_.reward_clip},
      {"return_normalizer", "formula",
       std::string("r' = clip(r / sqrt(var + epsilon), -clip, clip) when enabled; mean, var, "
                   "count: RunningMeanStd of each env's discounted return returns = gamma "
                   "returns + r (zeroed at episode ends)")},
      {"rollout", "num_envs", int64_t{num_envs_}},
      {"rollout", "steps_per_env", int64_t{steps_per_env_}},
      {"rollout", "layout",
       std::string("row t * num_envs + e: step t of the iteration, env e; rows [0, filled * "
                   "num_envs) are collected. obs: normalised; action: the Gaussian sample u; "
                   "reward: scaled, with gamma V(final obs) added at truncations; ended: 1 where "
                   "the episode ended")},
  };
}

std::vector<StateArray> PpoLearner::StateArrays() {
  const int64_t o = obs_size_, a = action_size_;
  const auto finite = [](const std::vector<double>& v) { return CheckFinite(v); };
  const auto nonnegative = [](const std::vector<double>& v) {
    for (double x : v) {
      if (!(x >= 0) || !std::isfinite(x)) return std::string("must be finite and not negative");
    }
    return std::string();
  };
  std::vector<StateArray> out = {
      {"obs_normalizer/mean", {o}, obs_stats_.mean().data(), nullptr, nullptr, finite},
      {"obs_normalizer/var", {o}, obs_stats_.var().data(), nullptr, nullptr, nonnegative},
      {"obs_normalizer/count", {}, &obs_stats_.count(), nullptr, nullptr, nonnegative},
  };
  const bool training = num_envs_ > 0;
  const int64_t n = config_.rollout_steps, e = num_envs_, steps = steps_per_env_;
  // Acting-only learners skip what continues training (its shapes depend on the run's envs).
  const auto add = [&](StateArray s) {
    if (!training) s.f64 = nullptr, s.f32 = nullptr, s.i64 = nullptr, s.check = nullptr;
    out.push_back(std::move(s));
  };
  add({"return_normalizer/mean", {}, &return_stats_.mean()[0], nullptr, nullptr, finite});
  add({"return_normalizer/var", {}, &return_stats_.var()[0], nullptr, nullptr, nonnegative});
  add({"return_normalizer/count", {}, &return_stats_.count(), nullptr, nullptr, nonnegative});
  add({"return_normalizer/returns", {e}, returns_.data(), nullptr, nullptr, finite});
  add({"rollout/obs", {n, o}, nullptr, rollout_.obs.data(), nullptr, finite});
  add({"rollout/action", {n, a}, nullptr, rollout_.action.data(), nullptr, finite});
  add({"rollout/log_prob", {n}, nullptr, rollout_.log_prob.data(), nullptr, finite});
  add({"rollout/value", {n}, nullptr, rollout_.value.data(), nullptr, finite});
  add({"rollout/reward", {n}, nullptr, rollout_.reward.data(), nullptr, finite});
  add({"rollout/ended", {n}, nullptr, rollout_.ended.data(), nullptr, finite});
  add({"rollout/filled", {}, nullptr, nullptr, &filled_, [steps](const std::vector<double>& v) {
         return v[0] >= 0 && v[0] < steps ? std::string()
                                          : "must be in [0, " + std::to_string(steps) + ")";
       }});
  add({"rollout/iterations", {}, nullptr, nullptr, &iterations_, nonnegative});
  return out;
}

}  // namespace bsac::algo
