#include "algo/bsac.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "algo/streams.h"
#include "kernels/loss.h"
#include "kernels/rng.h"

namespace bsac::algo {
namespace {

// Noise streams of one update: (update, purpose, segment row), each row's element b drawn at
// the global sample index b, so that no draw depends on the shard split.
enum Purpose : uint64_t { kNextAction = 0, kPolicyAction = 1 };

void FillNoise(float* noise, int rows, int begin, int size, uint64_t seed, uint64_t update,
               Purpose purpose) {
  for (int r = 0; r < rows; ++r) {
    kernels::FillNormal(noise + int64_t{r} * size, size, seed,
                        streams::Stream(streams::Purpose::kUpdateNoise,
                                        (update * 2 + purpose) * streams::kRowsPerPurpose + r),
                        begin);
  }
}

// dst[rows x size] = columns [begin, begin + size) of src[rows x batch].
void CopyColumns(float* dst, const float* src, int rows, int batch, int begin, int size) {
  for (int r = 0; r < rows; ++r) {
    std::copy_n(src + int64_t{r} * batch + begin, size, dst + int64_t{r} * size);
  }
}

}  // namespace

EntropyWeighting ParseEntropyWeighting(const std::string& name) {
  if (name == "mean") return EntropyWeighting::kMean;
  if (name == "sum") return EntropyWeighting::kSum;
  if (name == "per-node") return EntropyWeighting::kPerNode;
  throw std::invalid_argument("unknown entropy weighting '" + name +
                              "' (known: mean, sum, per-node)");
}

std::string ToString(EntropyWeighting weighting) {
  switch (weighting) {
    case EntropyWeighting::kMean: return "mean";
    case EntropyWeighting::kSum: return "sum";
    case EntropyWeighting::kPerNode: return "per-node";
  }
  return "?";
}

Variant ParseVariant(const std::string& name) {
  if (name == "target-q") return Variant::kTargetQ;
  if (name == "v-network") return Variant::kValueNetwork;
  throw std::invalid_argument("unknown variant '" + name + "' (known: target-q, v-network)");
}

std::string ToString(Variant variant) {
  return variant == Variant::kTargetQ ? "target-q" : "v-network";
}

struct BsacLearner::Shard {
  // One workspace per network, shared by its passes (the soft value's target evaluation, the
  // losses' forward and backward run one after the other on a shard): half the cache footprint
  // of a workspace per pass.
  DagActor::Workspace actor_ws;
  Critic::Workspace critic_ws;
  Critic::Workspace value_ws;  // kValueNetwork
  std::vector<float> noise, next_noise;       // [A x b], node-segment rows
  std::vector<float> batch_action;            // [A x b], this shard's replayed actions
  std::vector<float> target;                  // y [b]
  std::vector<float> d_log_prob;              // [m x b]
  std::vector<float> actor_grad, critic_grad, value_grad;
  // Partial sums of this shard (double), reduced in shard order.
  double critic_loss = 0, actor_loss = 0, q_sum = 0, value_loss = 0;
  std::vector<double> log_prob_sum;           // per evaluation position
};

BsacLearner::BsacLearner(BsnSpec spec, int obs_size, std::vector<float> action_scale,
                         BsacConfig config, int threads, int num_envs)
    : config_(config),
      actor_(std::move(spec), obs_size, std::move(action_scale),
             ActorConfig{config.hidden, config.log_std}),
      critic_(obs_size, actor_.action_size(), config.hidden),
      value_(obs_size, 0, config.hidden, 1),
      arena_(std::make_unique<ShardArena>(std::max(1, threads))) {
  if (config_.shard_size < 0) {
    throw std::invalid_argument("shard size must be positive (or 0 for the default), got " +
                                std::to_string(config_.shard_size));
  }
  actor_.Declare(actor_params_, "actor/");
  actor_params_.Allocate();
  actor_.Bind(actor_params_, "actor/");
  actor_.Initialize(actor_params_, config_.seed);
  const bool v_net = config_.variant == Variant::kValueNetwork;
  critic_.Declare(critic_params_, "critic/");
  critic_params_.Allocate();
  if (!v_net) {
    critic_.Declare(critic_target_params_, "critic/");
    critic_target_params_.Allocate();
  }
  critic_.Bind(critic_params_, "critic/");
  critic_.Initialize(critic_params_, config_.seed);
  if (!v_net) critic_target_params_.CopyValuesFrom(critic_params_);
  if (v_net) {
    for (auto* arena : {&value_params_, &value_target_params_}) {
      value_.Declare(*arena, "value/");
      arena->Allocate();
    }
    value_.Bind(value_params_, "value/");
    // A seed of its own: the critics' stream numbers, but other draws.
    value_.Initialize(value_params_, config_.seed ^ 0x56616c75654e6574ull);
    value_target_params_.CopyValuesFrom(value_params_);
  }

  const BsnSpec& s = actor_.spec();
  const int temperatures = config_.weighting == EntropyWeighting::kPerNode ? s.num_nodes() : 1;
  log_alpha_.assign(temperatures, static_cast<float>(std::log(config_.initial_alpha)));
  // -|A_n| in tanh space is -|A_n| + sum log(scale) in the env's units, where log-probs live.
  const bool squashed = config_.entropy_space == EntropySpace::kSquashed;
  if (config_.weighting == EntropyWeighting::kPerNode) {
    for (int k = 0; k < s.num_nodes(); ++k) {
      const int i = s.order()[k];
      target_entropy_.push_back(-static_cast<float>(s.node(i).actions.size()) +
                                (squashed ? actor_.NodeLogScale(i) : 0.0f));
    }
  } else {
    float shift = 0;
    for (int i = 0; squashed && i < s.num_nodes(); ++i) shift += actor_.NodeLogScale(i);
    target_entropy_.push_back(-static_cast<float>(s.action_size()) + shift);
  }
  const auto adam = [&](double lr) {
    return kernels::AdamConfig{lr, 0.9, 0.999, 1e-8, config_.max_grad_norm};
  };
  actor_opt_ = kernels::Adam(actor_params_.size(), adam(config_.actor_lr));
  critic_opt_ = kernels::Adam(critic_params_.size(), adam(config_.critic_lr));
  if (v_net) value_opt_ = kernels::Adam(value_params_.size(), adam(config_.critic_lr));
  alpha_opt_ = kernels::Adam(temperatures, kernels::AdamConfig{config_.alpha_lr});
  copies_.Add(&actor_params_, &actor_opt_, nullptr);
  copies_.Add(&critic_params_, &critic_opt_, v_net ? nullptr : &critic_target_params_);
  copies_.Add(&value_params_, &value_opt_, v_net ? &value_target_params_ : nullptr);
  settings_ = BsacSettingsTable().Make(config_);
  settings_->MarkAllGiven();
  InitCollection({config_.batch, config_.replay_capacity, config_.random_steps,
                  config_.updates_per_step, config_.seed, config_.update_schedule},
                 obs_size, actor_.action_size(), num_envs);
}

BsacLearner::~BsacLearner() = default;

std::vector<float> BsacLearner::EntropyWeights() const {
  const int m = actor_.spec().num_nodes();
  std::vector<float> c(m);
  for (int k = 0; k < m; ++k) {
    switch (config_.weighting) {
      case EntropyWeighting::kMean: c[k] = std::exp(log_alpha_[0]) / m; break;
      case EntropyWeighting::kSum: c[k] = std::exp(log_alpha_[0]); break;
      case EntropyWeighting::kPerNode: c[k] = std::exp(log_alpha_[k]); break;
    }
  }
  return c;
}

int BsacLearner::AutoShardSize(int batch) {
  return std::max(128, (batch / 4 + 15) / 16 * 16);
}

void BsacLearner::RunShards(int batch, const std::function<void(Shard&, int, int)>& fn) {
  const int shard = ShardSize(batch), count = ShardCount(batch);
  while (static_cast<int>(shards_.size()) < count) shards_.push_back(std::make_unique<Shard>());
  const int a = actor_.action_size(), m = actor_.spec().num_nodes();
  for (int i = 0; i < count; ++i) {
    Shard& sh = *shards_[i];
    const int size = std::min(shard, batch - i * shard);
    if (sh.actor_ws.batch != size) {
      actor_.PrepareWorkspace(sh.actor_ws, size);
      critic_.PrepareWorkspace(sh.critic_ws, size);
      if (config_.variant == Variant::kValueNetwork) {
        value_.PrepareWorkspace(sh.value_ws, size);
      }
      sh.noise.assign(size_t(a) * size, 0.0f);
      sh.next_noise.assign(size_t(a) * size, 0.0f);
      sh.batch_action.assign(size_t(a) * size, 0.0f);
      sh.target.assign(size, 0.0f);
      sh.d_log_prob.assign(size_t(m) * size, 0.0f);
    }
    if (sh.actor_grad.size() != size_t(actor_params_.size())) {
      sh.actor_grad.assign(actor_params_.size(), 0.0f);
      sh.critic_grad.assign(critic_params_.size(), 0.0f);
      sh.value_grad.assign(value_params_.size(), 0.0f);
    }
  }
  copies_.Refresh();  // after a step of the originals alone
  const auto zero_stale = [this](Shard& sh) {
    for (auto grads : stale_grads_) std::fill((sh.*grads).begin(), (sh.*grads).end(), 0.0f);
  };
  arena_->ForEach(count, [&](int i) {
    zero_stale(*shards_[i]);
    fn(*shards_[i], i * shard, std::min(shard, batch - i * shard));
  });
  // Shards of an earlier, larger batch (direct callers may change the batch).
  for (size_t i = count; i < shards_.size(); ++i) zero_stale(*shards_[i]);
  stale_grads_.clear();
}

// One pass over the shards' gradients, the optimiser state and the targets (Adam's StepSum)
// instead of three (sum, step, Polyak), each a parallel region of its own.
void BsacLearner::StepOnShards(int net, std::vector<float> Shard::*grads, int shards,
                               bool with_target) {
  grad_parts_.resize(shards);  // no allocation after the first update
  for (int i = 0; i < shards; ++i) grad_parts_[i] = (shards_[i].get()->*grads).data();
  if (copies_.Step(*arena_, net, grad_parts_.data(), shards, with_target,
                   static_cast<float>(config_.tau))) {
    stale_grads_.push_back(grads);
  }
}

void BsacLearner::UpdateCritic(const ReplayBatch& batch, uint64_t update_index,
                               const UpdateNoise* noise, const std::vector<float>& c,
                               UpdateStats& stats) {
  const int bsz = batch.batch, a = actor_.action_size(), m = actor_.spec().num_nodes();
  const int o = actor_.obs_size();
  const int shards = ShardCount(bsz);
  const float gamma = static_cast<float>(config_.gamma), inv_b = 1.0f / bsz;
  const float scale = static_cast<float>(config_.reward_scale);
  const bool v_net = config_.variant == Variant::kValueNetwork;

  RunShards(bsz, [&](Shard& sh, int begin, int size) {
    const int copy = copies_.For(arena_->Slot());
    const float* actor = copies_.Params(kActor, copy);
    const float* critic = copies_.Params(kCritic, copy);
    const float* obs = batch.obs.data() + int64_t{begin} * o;
    const float* next_obs = batch.next_obs.data() + int64_t{begin} * o;
    // The soft value min_i Q_i(x, a) - sum_n c_n log pi_n(a_n), a ~ pi(x): at x = s' through
    // the target critics (target-q), or at x = s through the critics before their step, as
    // V(s)'s target (v-network). No gradient into the actor or the critics.
    const float* x = v_net ? obs : next_obs;
    if (noise != nullptr) {
      CopyColumns(sh.next_noise.data(), noise->next_action, a, bsz, begin, size);
    } else {
      FillNoise(sh.next_noise.data(), a, begin, size, config_.seed, update_index, kNextAction);
    }
    actor_.Forward(actor, x, sh.next_noise.data(), sh.actor_ws);
    critic_.Forward(v_net ? critic : copies_.Target(kCritic, copy), x, sh.actor_ws.action.data(),
                    sh.critic_ws);
    for (int b = 0; b < size; ++b) {
      float soft_v = std::min(sh.critic_ws.q[b], sh.critic_ws.q[size + b]);
      for (int k = 0; k < m; ++k) soft_v -= c[k] * sh.actor_ws.node_log_prob[k * size + b];
      sh.target[b] = soft_v;
    }
    if (v_net) {
      // L_V, then the critic target from V'(s').
      const float* value = copies_.Params(kValue, copy);
      value_.Forward(value, obs, nullptr, sh.value_ws);
      sh.value_loss = kernels::SquaredErrorSum(sh.value_ws.dq.data(), sh.value_ws.q.data(),
                                               sh.target.data(), size, inv_b);
      value_.Backward(value, sh.value_grad.data(), obs, nullptr, false, sh.value_ws);
      value_.Forward(copies_.Target(kValue, copy), next_obs, nullptr, sh.value_ws);
      std::copy_n(sh.value_ws.q.data(), size, sh.target.data());
    }
    // y = k r + gamma (1 - terminated) next value.
    for (int b = 0; b < size; ++b) {
      const int g = begin + b;
      sh.target[b] = scale * batch.reward[g] + gamma * (1.0f - batch.terminated[g]) * sh.target[b];
    }
    CriticLossAndBackward(sh, critic, batch, obs, begin, size, inv_b);
  });
  for (int i = 0; i < shards; ++i) {
    stats.critic_loss += shards_[i]->critic_loss;
    stats.mean_q += shards_[i]->q_sum;
    if (v_net) stats.value_loss += shards_[i]->value_loss;
  }
  stats.critic_loss /= bsz;
  stats.mean_q /= bsz;
  stats.value_loss /= bsz;
  // The targets follow in the same pass: Q' (target-q) is not read again in this update, nor
  // V' (v-network), so their Polyak step may come before the actor's.
  StepOnShards(kCritic, &Shard::critic_grad, shards, !v_net);
  if (v_net) StepOnShards(kValue, &Shard::value_grad, shards, true);
}

void BsacLearner::CriticLossAndBackward(Shard& sh, const float* critic,
                                        const ReplayBatch& batch, const float* obs, int begin,
                                        int size, float inv_b) {
  const int a = actor_.action_size(), bsz = batch.batch;
  // The batch's actions, this shard's columns of the feature-major [A x B].
  CopyColumns(sh.batch_action.data(), batch.action.data(), a, bsz, begin, size);
  critic_.Forward(critic, obs, sh.batch_action.data(), sh.critic_ws);
  sh.critic_loss = 0;
  sh.q_sum = 0;
  for (int g = 0; g < 2; ++g) {
    sh.critic_loss = kernels::SquaredErrorSum(sh.critic_ws.dq.data() + g * size,
                                              sh.critic_ws.q.data() + g * size, sh.target.data(),
                                              size, inv_b, sh.critic_loss);
  }
  for (int b = 0; b < size; ++b) sh.q_sum += sh.critic_ws.q[b];
  critic_.Backward(critic, sh.critic_grad.data(), obs, sh.batch_action.data(), false,
                   sh.critic_ws);
}

UpdateStats BsacLearner::Update(const ReplayBatch& batch, uint64_t update_index,
                                const UpdateNoise* noise) {
  const int bsz = batch.batch, a = actor_.action_size(), m = actor_.spec().num_nodes();
  const int o = actor_.obs_size();
  const int shards = ShardCount(bsz);
  const float inv_b = 1.0f / bsz;
  const std::vector<float> c = EntropyWeights();
  const uint64_t seed = config_.seed;

  UpdateStats stats;
  // A copy of the networks for each thread that runs a shard (one shard: the originals alone).
  copies_.Prepare(std::min(arena_->threads(), shards));
  UpdateCritic(batch, update_index, noise, c, stats);

  // Actor: reparameterised actions through the updated critics.
  RunShards(bsz, [&](Shard& sh, int begin, int size) {
    const int copy = copies_.For(arena_->Slot());
    const float* actor = copies_.Params(kActor, copy);
    const float* critic = copies_.Params(kCritic, copy);
    const float* obs = batch.obs.data() + int64_t{begin} * o;
    if (noise != nullptr) {
      CopyColumns(sh.noise.data(), noise->policy_action, a, bsz, begin, size);
    } else {
      FillNoise(sh.noise.data(), a, begin, size, seed, update_index, kPolicyAction);
    }
    actor_.Forward(actor, obs, sh.noise.data(), sh.actor_ws);
    critic_.Forward(critic, obs, sh.actor_ws.action.data(), sh.critic_ws);
    sh.actor_loss = 0;
    sh.log_prob_sum.assign(m, 0.0);
    for (int b = 0; b < size; ++b) {
      const float q1 = sh.critic_ws.q[b], q2 = sh.critic_ws.q[size + b];
      float entropy_term = 0;
      for (int k = 0; k < m; ++k) {
        const float lp = sh.actor_ws.node_log_prob[k * size + b];
        entropy_term += c[k] * lp;
        sh.log_prob_sum[k] += lp;
        sh.d_log_prob[k * size + b] = c[k] * inv_b;
      }
      sh.actor_loss += double{entropy_term} - std::min(q1, q2);
      sh.critic_ws.dq[b] = q1 <= q2 ? -inv_b : 0.0f;
      sh.critic_ws.dq[size + b] = q1 <= q2 ? 0.0f : -inv_b;
    }
    critic_.Backward(critic, nullptr, obs, sh.actor_ws.action.data(), true, sh.critic_ws);
    actor_.Backward(actor, sh.actor_grad.data(), obs, sh.noise.data(),
                    sh.critic_ws.daction.data(), sh.d_log_prob.data(), sh.actor_ws);
  });
  std::vector<double> mean_log_prob(m, 0.0);
  for (int i = 0; i < shards; ++i) {
    stats.actor_loss += shards_[i]->actor_loss;
    for (int k = 0; k < m; ++k) mean_log_prob[k] += shards_[i]->log_prob_sum[k];
  }
  stats.actor_loss /= bsz;
  for (double& lp : mean_log_prob) lp /= bsz;
  StepOnShards(kActor, &Shard::actor_grad, shards, false);

  // Temperature: d/d log(alpha) of -log(alpha) (log pi + target) averaged over the batch.
  if (config_.auto_alpha) {
    std::vector<float> grad(log_alpha_.size());
    if (config_.weighting == EntropyWeighting::kPerNode) {
      for (int k = 0; k < m; ++k) {
        grad[k] = static_cast<float>(-(mean_log_prob[k] + target_entropy_[k]));
        stats.alpha_loss += -log_alpha_[k] * (mean_log_prob[k] + target_entropy_[k]);
      }
    } else {
      double joint = 0;
      for (double lp : mean_log_prob) joint += lp;
      grad[0] = static_cast<float>(-(joint + target_entropy_[0]));
      stats.alpha_loss = -log_alpha_[0] * (joint + target_entropy_[0]);
    }
    alpha_opt_.Step(log_alpha_.data(), grad.data());
  }

  ++updates_;

  // Per node: log_alpha_ is in evaluation order, the metrics' columns in the spec's.
  for (int i = 0; i < static_cast<int>(log_alpha_.size()); ++i) {
    const int k = log_alpha_.size() == 1 ? 0 : actor_.eval_position(i);
    stats.alpha.push_back(std::exp(double{log_alpha_[k]}));
  }
  stats.entropy.assign(m, 0.0);
  for (int i = 0; i < m; ++i) stats.entropy[i] = -mean_log_prob[actor_.eval_position(i)];
  return stats;
}

int64_t BsacLearner::SplitActWeights() {
  // Within one L2 a whole actor is faster on one core than split; beyond it each core reads its
  // share from its own L2 (measured: docs/bench-log/). Below 1 MB the forward takes about 12 us
  // or less, and the split's fork and join cost more than it saves (Zen 3, 512 KB L2: SAC
  // Humanoid's 668 KB actor took 15.7 us split against 11.9 us whole; bench/README.md).
  static const int64_t floats = [] {
    const long l2 = sysconf(_SC_LEVEL2_CACHE_SIZE);
    return std::max(l2 > 0 ? int64_t{l2} : int64_t{0}, int64_t{1} << 20) / 4;
  }();
  return floats;
}

void BsacLearner::Act(const float* obs, int count, bool deterministic, uint64_t stream,
                      float* action) {
  const int a = actor_.action_size();
  if (act_ws_.batch != count) {
    const int threads = arena_->threads();
    act_plan_ = actor_.PlanSplit(
        count == 1 && threads > 1 &&
                static_cast<int64_t>(actor_params_.size()) >= SplitActWeights()
            ? threads
            : 1);
    actor_.PrepareWorkspace(act_ws_, count, act_plan_.tasks);
    act_noise_.assign(size_t(a) * count, 0.0f);
    act_ws_.log_probs = false;
  }
  if (!deterministic) kernels::FillNormal(act_noise_.data(), int64_t{a} * count, config_.seed, stream);
  const float* noise = deterministic ? nullptr : act_noise_.data();
  // Read through a const view: a non-const access would count as a change of the values.
  const kernels::ParamArena& params = actor_params_;
  const DagActor::Columns* columns = count == 1 ? act_columns_.Get(actor_, params) : nullptr;
  if (act_plan_.tasks > 1) {
    actor_.ForwardSplit(params.data(), obs, noise, act_ws_, act_plan_,
                        [this](int tasks, const std::function<void(int)>& fn) {
                          arena_->ForEach(tasks, fn);
                        },
                        columns);
  } else {
    actor_.Forward(params.data(), obs, noise, act_ws_, columns);
  }
  for (int e = 0; e < count; ++e) {
    for (int d = 0; d < a; ++d) action[int64_t{e} * a + d] = act_ws_.action[int64_t{d} * count + e];
  }
}

double BsacLearner::UpdateFlopsPerSample() const {
  // Critic pass: target actor fwd + target critic fwd + critic fwd + bwd (2x fwd);
  // actor pass: actor fwd + critic fwd + critic input bwd (~1x fwd) + actor bwd (2x fwd).
  const double af = actor_.ForwardFlopsPerSample(), cf = critic_.ForwardFlopsPerSample();
  const double actor_pass = af + cf + cf + 2 * af;
  if (config_.variant == Variant::kValueNetwork) {
    // Value target (actor + critic fwd), V fwd + bwd, V' fwd, critic fwd + bwd.
    const double vf = value_.ForwardFlopsPerSample();
    return (af + cf + 3 * vf + vf + 3 * cf) + actor_pass;
  }
  return (af + cf + cf + 2 * cf) + actor_pass;
}

}  // namespace bsac::algo
