#include "algo/td3.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "algo/bsac.h"
#include "algo/registry.h"
#include "kernels/loss.h"
#include "kernels/rng.h"

namespace bsac::algo {
namespace {

// The smoothing noise of update u, action row d: its element b drawn at the global sample index
// b, so that no draw depends on the shard split.

BsnSpec SpecFor(const Td3Config& c, const LearnerContext& ctx) {
  return ctx.structure_toml.empty() ? LoadBsn(c.bsn, ctx.action_size)
                                    : ParseBsnToml(ctx.structure_toml, ctx.action_size, c.bsn);
}

Algorithm Td3Family(std::string name, std::string summary, Td3Config defaults) {
  Algorithm a;
  a.name = name;
  a.summary = std::move(summary);
  defaults.algorithm = name;
  a.defaults = [defaults] { return Td3SettingsTable().Make(defaults); };
  a.label = [name](const Settings& s) {
    const std::string& bsn = SettingsOf<Td3Config>(s).bsn;
    return bsn == "sac" ? name : name + "-" + bsn;
  };
  a.check = [](const Settings& s, const LearnerContext& ctx) {
    SpecFor(SettingsOf<Td3Config>(s), ctx);
  };
  a.create = [name](const Settings& s, const LearnerContext& ctx) -> std::unique_ptr<Learner> {
    Td3Config c = SettingsOf<Td3Config>(s);
    c.seed = ctx.seed;
    c.algorithm = name;
    return std::make_unique<Td3Learner>(SpecFor(c, ctx), ctx.obs_size, ctx.action_scale, c,
                                        ctx.threads, ctx.num_envs);
  };
  return a;
}

int64_t Covered(const kernels::ParamArena& arena) {
  int64_t n = 0;
  for (const auto& v : arena.views()) n += v.size;
  return n;
}

}  // namespace

const SettingsTable<Td3Config>& Td3SettingsTable() {
  using C = Td3Config;
  static const SettingsTable<C> table = [] {
    SettingsTable<C> t;
    AddOffPolicySettings(t, "actor structure: sac (one node, plain TD3/DDPG) or a BSN preset or "
                            "spec file (a DAG of deterministic sub-policies)")
          .Add("critic_lr", &C::critic_lr, "critic learning rate", Positive<double>())
          .Add("exploration_noise", &C::exploration_noise,
               "std of the Gaussian exploration noise on mu(s), in [-1, 1] action units",
               AtLeast(0.0))
          .Add("policy_noise", &C::policy_noise,
               "std of the target policy smoothing noise (0: none, as DDPG)", AtLeast(0.0))
          .Add("noise_clip", &C::noise_clip, "clip of the smoothing noise", AtLeast(0.0))
          .Add("policy_delay", &C::policy_delay,
               "critic updates per actor and target update (DDPG: 1)", AtLeast(1))
          .Add("twin_critics", &C::twin_critics,
               "two critics and the min of their targets (DDPG: false)")
          .Add("shard_size", &C::shard_size,
               "samples per update shard, fixed across thread counts (0: 128, or batch/4 above "
               "512)",
               AtLeast(0));
    return t;
  }();
  return table;
}

Td3Config DdpgDefaults() {
  Td3Config c;
  c.policy_noise = 0.0;
  c.policy_delay = 1;
  c.twin_critics = false;
  c.algorithm = "ddpg";
  return c;
}

Algorithm Td3Algorithm() {
  return Td3Family("td3", "TD3 (twin critics, target smoothing, delayed actor); --bsn: a DAG actor",
                   Td3Config{});
}

Algorithm DdpgAlgorithm() {
  return Td3Family("ddpg", "DDPG as in the TD3 paper (one critic, no smoothing, no delay)",
                   DdpgDefaults());
}

struct Td3Learner::Shard {
  DagActor::Workspace actor_ws;
  Critic::Workspace critic_ws;
  std::vector<float> batch_action;  // [A x b], this shard's replayed actions
  std::vector<float> noise;         // [A x b], smoothing noise, joint action rows
  std::vector<float> next_action;   // [A x b]
  std::vector<float> target;        // y [b]
  std::vector<float> actor_grad, critic_grad;
  double critic_loss = 0, actor_loss = 0, q_sum = 0;
};

Td3Learner::Td3Learner(BsnSpec spec, int obs_size, std::vector<float> action_scale,
                       Td3Config config, int threads, int num_envs)
    : config_(std::move(config)),
      actor_(std::move(spec), obs_size, std::move(action_scale), ActorConfig{config_.hidden, {}}),
      critic_(obs_size, actor_.action_size(), config_.hidden, config_.twin_critics ? 2 : 1),
      arena_(threads) {
  if (config_.shard_size < 0) throw std::invalid_argument("shard size must be >= 0");
  for (auto* arena : {&actor_params_, &actor_target_params_}) {
    actor_.Declare(*arena, "actor/");
    arena->Allocate();
  }
  actor_.Bind(actor_params_, "actor/");
  actor_.Initialize(actor_params_, config_.seed);
  actor_target_params_.CopyValuesFrom(actor_params_);
  for (auto* arena : {&critic_params_, &critic_target_params_}) {
    critic_.Declare(*arena, "critic/");
    arena->Allocate();
  }
  critic_.Bind(critic_params_, "critic/");
  critic_.Initialize(critic_params_, config_.seed);
  critic_target_params_.CopyValuesFrom(critic_params_);
  const auto adam = [](double lr) { return kernels::AdamConfig{lr, 0.9, 0.999, 1e-8, 0.0}; };
  actor_opt_ = kernels::Adam(actor_params_.size(), adam(config_.actor_lr));
  critic_opt_ = kernels::Adam(critic_params_.size(), adam(config_.critic_lr));
  copies_.Add(&actor_params_, &actor_opt_, &actor_target_params_);
  copies_.Add(&critic_params_, &critic_opt_, &critic_target_params_);
  settings_ = Td3SettingsTable().Make(config_);
  settings_->MarkAllGiven();
  InitCollection({config_.batch, config_.replay_capacity, config_.random_steps,
                  config_.updates_per_step, config_.seed, config_.update_schedule},
                 obs_size, actor_.action_size(), num_envs);
}

Td3Learner::~Td3Learner() = default;

std::string Td3Learner::Summary() const {
  const BsnSpec& s = actor_.spec();
  return (config_.algorithm == "ddpg" ? std::string("DDPG") : std::string("TD3")) +
         (s.num_nodes() == 1 ? std::string()
                             : " with the deterministic DAG actor '" + s.name() + "' (" +
                                   std::to_string(s.num_nodes()) + " nodes)") +
         ", " + (config_.twin_critics ? "twin critics" : "one critic") + ", policy delay " +
         std::to_string(config_.policy_delay);
}

int Td3Learner::ShardSize(int batch) const {
  return config_.shard_size > 0 ? config_.shard_size : BsacLearner::AutoShardSize(batch);
}

void Td3Learner::RunShards(int batch, const std::function<void(Shard&, int, int)>& fn) {
  const int shard = ShardSize(batch), count = (batch + shard - 1) / shard;
  while (static_cast<int>(shards_.size()) < count) shards_.push_back(std::make_unique<Shard>());
  const int a = actor_.action_size();
  for (int i = 0; i < count; ++i) {
    Shard& sh = *shards_[i];
    const int size = std::min(shard, batch - i * shard);
    if (sh.actor_ws.batch != size) {
      actor_.PrepareWorkspace(sh.actor_ws, size);
      critic_.PrepareWorkspace(sh.critic_ws, size);
      sh.batch_action.assign(size_t(a) * size, 0.0f);
      sh.noise.assign(size_t(a) * size, 0.0f);
      sh.next_action.assign(size_t(a) * size, 0.0f);
      sh.target.assign(size, 0.0f);
    }
    if (sh.actor_grad.size() != size_t(actor_params_.size())) {
      sh.actor_grad.assign(actor_params_.size(), 0.0f);
      sh.critic_grad.assign(critic_params_.size(), 0.0f);
    }
  }
  copies_.Refresh();  // after a step of the originals alone
  const auto zero_stale = [this](Shard& sh) {
    for (auto grads : stale_grads_) std::fill((sh.*grads).begin(), (sh.*grads).end(), 0.0f);
  };
  arena_.ForEach(count, [&](int i) {
    zero_stale(*shards_[i]);
    fn(*shards_[i], i * shard, std::min(shard, batch - i * shard));
  });
  // Shards of an earlier, larger batch (direct callers may change the batch).
  for (size_t i = count; i < shards_.size(); ++i) zero_stale(*shards_[i]);
  stale_grads_.clear();
}

void Td3Learner::Step(Net net, std::vector<float> Shard::*grads, int shards) {
  grad_parts_.resize(shards);
  for (int i = 0; i < shards; ++i) grad_parts_[i] = (shards_[i].get()->*grads).data();
  if (copies_.Step(arena_, net, grad_parts_.data(), shards, false,
                   static_cast<float>(config_.tau))) {
    stale_grads_.push_back(grads);
  }
}

Td3Stats Td3Learner::Update(const ReplayBatch& batch, uint64_t update_index,
                            const float* given_noise) {
  const int bsz = batch.batch, a = actor_.action_size(), o = actor_.obs_size();
  const int heads = critic_.heads();
  const int shards = (bsz + ShardSize(bsz) - 1) / ShardSize(bsz);
  // A copy of the networks for each thread that runs a shard (one shard: the originals alone).
  copies_.Prepare(std::min(arena_.threads(), shards));
  const float gamma = static_cast<float>(config_.gamma), inv_b = 1.0f / bsz;
  const float sigma = static_cast<float>(config_.policy_noise);
  const float clip = static_cast<float>(config_.noise_clip);
  Td3Stats stats;

  // Critic.
  RunShards(bsz, [&](Shard& sh, int begin, int size) {
    const int copy = copies_.For(arena_.Slot());
    const float* critic = copies_.Params(kCritic, copy);
    const float* obs = batch.obs.data() + int64_t{begin} * o;
    const float* next_obs = batch.next_obs.data() + int64_t{begin} * o;
    actor_.Forward(copies_.Target(kActor, copy), next_obs, nullptr, sh.actor_ws);
    std::copy_n(sh.actor_ws.action.data(), size_t(a) * size, sh.next_action.data());
    if (sigma > 0) {
      for (int d = 0; d < a; ++d) {
        float* row = sh.noise.data() + int64_t{d} * size;
        if (given_noise != nullptr) {
          std::copy_n(given_noise + int64_t{d} * bsz + begin, size, row);
        } else {
          kernels::FillNormal(row, size, config_.seed,
                              streams::Stream(streams::Purpose::kSmoothing,
                                              update_index * streams::kRowsPerPurpose + d),
                              begin);
        }
        float* next = sh.next_action.data() + int64_t{d} * size;
        for (int b = 0; b < size; ++b) {
          const float eps = std::clamp(sigma * row[b], -clip, clip);
          next[b] = std::clamp(next[b] + eps, -1.0f, 1.0f);
        }
      }
    }
    critic_.Forward(copies_.Target(kCritic, copy), next_obs, sh.next_action.data(),
                    sh.critic_ws);
    for (int b = 0; b < size; ++b) {
      float q = sh.critic_ws.q[b];
      if (heads == 2) q = std::min(q, sh.critic_ws.q[size + b]);
      const int g = begin + b;
      sh.target[b] = batch.reward[g] + gamma * (1.0f - batch.terminated[g]) * q;
    }
    for (int d = 0; d < a; ++d) {
      std::copy_n(batch.action.data() + int64_t{d} * bsz + begin, size,
                  sh.batch_action.data() + int64_t{d} * size);
    }
    critic_.Forward(critic, obs, sh.batch_action.data(), sh.critic_ws);
    sh.critic_loss = 0;
    sh.q_sum = 0;
    for (int g = 0; g < heads; ++g) {
      sh.critic_loss = kernels::SquaredErrorSum(sh.critic_ws.dq.data() + g * size,
                                                sh.critic_ws.q.data() + g * size,
                                                sh.target.data(), size, inv_b, sh.critic_loss);
    }
    for (int b = 0; b < size; ++b) sh.q_sum += sh.critic_ws.q[b];
    critic_.Backward(critic, sh.critic_grad.data(), obs, sh.batch_action.data(), false,
                     sh.critic_ws);
  });
  for (int i = 0; i < shards; ++i) {
    stats.critic_loss += shards_[i]->critic_loss;
    stats.mean_q += shards_[i]->q_sum;
  }
  stats.critic_loss /= bsz;
  stats.mean_q /= bsz;
  Step(kCritic, &Shard::critic_grad, shards);

  // Actor and targets, every policy_delay critic updates.
  stats.actor_loss = last_.actor_loss;
  if ((update_index + 1) % static_cast<uint64_t>(config_.policy_delay) == 0) {
    RunShards(bsz, [&](Shard& sh, int begin, int size) {
      const int copy = copies_.For(arena_.Slot());
      const float* actor = copies_.Params(kActor, copy);
      const float* critic = copies_.Params(kCritic, copy);
      const float* obs = batch.obs.data() + int64_t{begin} * o;
      actor_.Forward(actor, obs, nullptr, sh.actor_ws);
      critic_.Forward(critic, obs, sh.actor_ws.action.data(), sh.critic_ws);
      sh.actor_loss = 0;
      for (int b = 0; b < size; ++b) {
        sh.actor_loss -= sh.critic_ws.q[b];
        sh.critic_ws.dq[b] = -inv_b;
        if (heads == 2) sh.critic_ws.dq[size + b] = 0.0f;
      }
      critic_.Backward(critic, nullptr, obs, sh.actor_ws.action.data(), true, sh.critic_ws);
      actor_.Backward(actor, sh.actor_grad.data(), obs, nullptr,
                      sh.critic_ws.daction.data(), nullptr, sh.actor_ws);
    });
    stats.actor_loss = 0;
    for (int i = 0; i < shards; ++i) stats.actor_loss += shards_[i]->actor_loss;
    stats.actor_loss /= bsz;
    Step(kActor, &Shard::actor_grad, shards);
    copies_.Polyak(arena_, {kActor, kCritic}, static_cast<float>(config_.tau));
  }
  ++updates_;
  return stats;
}

void Td3Learner::Act(const float* obs, int count, bool deterministic, uint64_t stream,
                     float* action) {
  const int a = actor_.action_size();
  if (act_ws_.batch != count) {
    actor_.PrepareWorkspace(act_ws_, count);
    act_noise_.assign(size_t(a) * count, 0.0f);
    act_ws_.log_probs = false;
  }
  // Read through a const view: a non-const access would count as a change of the values.
  const kernels::ParamArena& params = actor_params_;
  actor_.Forward(params.data(), obs, nullptr, act_ws_,
                 count == 1 ? act_columns_.Get(actor_, params) : nullptr);
  if (!deterministic) kernels::FillNormal(act_noise_.data(), int64_t{a} * count, config_.seed, stream);
  const float sigma = static_cast<float>(config_.exploration_noise);
  for (int e = 0; e < count; ++e) {
    for (int d = 0; d < a; ++d) {
      float v = act_ws_.action[int64_t{d} * count + e];
      if (!deterministic) v = std::clamp(v + sigma * act_noise_[int64_t{e} * a + d], -1.0f, 1.0f);
      action[int64_t{e} * a + d] = v;
    }
  }
}

std::vector<MetricColumn> Td3Learner::MetricColumns() const {
  return {{"critic_loss", true}, {"actor_loss", true}, {"mean_q", false}};
}

std::vector<double> Td3Learner::Metrics() const {
  return {last_.critic_loss, last_.actor_loss, last_.mean_q};
}

void Td3Learner::SetMetrics(const std::vector<double>& v) {
  if (v.size() != 3) throw std::invalid_argument("TD3 metrics: 3 values expected");
  last_ = {v[0], v[1], v[2]};
}

std::vector<NetworkRow> Td3Learner::Networks() {
  NetworkRow actor;
  actor.name = "actor";
  actor.params = actor_params_.data();
  actor.size = actor_params_.size();
  actor.tensors = actor_.ReadableTensors(actor_params_);
  actor.covered = Covered(actor_params_);
  actor.optimizer = &actor_opt_;
  actor.target = actor_target_params_.data();
  actor.target_name = "actor_target";
  actor.attributes = actor_.Describe();
  for (auto& at : actor.attributes) {
    if (at.group.empty() && at.name == "policy") {
      at.value = std::string(
          "deterministic, per node: x = concat(obs, parent actions); h0 = relu(layer0 x); h1 = "
          "relu(layer1 h0); action = tanh(rows 0..A_n-1 of head h1) (the log_std rows are "
          "unused); env action = low + (action + 1) / 2 (high - low)");
    }
  }
  actor.target_attributes = actor.attributes;
  NetworkRow critic;
  critic.name = "critic";
  critic.params = critic_params_.data();
  critic.size = critic_params_.size();
  critic.tensors = critic_.ReadableTensors(critic_params_, "critic/");
  critic.covered = Covered(critic_params_);
  critic.optimizer = &critic_opt_;
  critic.target = critic_target_params_.data();
  critic.target_name = "critic_target";
  critic.attributes = critic_.Describe();
  critic.attributes.push_back({"", "heads", int64_t{critic_.heads()}});
  critic.target_attributes = critic_.Describe();
  return {actor, critic};
}

std::vector<FileAttribute> Td3Learner::StructureAttributes() const {
  return BsnAttributes(actor_.spec());
}

double Td3Learner::UpdateFlopsPerSample() const {
  // Critic pass: target actor fwd, target critic fwd, critic fwd + bwd; actor pass (every
  // policy_delay): actor fwd, critic fwd, critic input bwd (~1x fwd), actor bwd (2x fwd).
  const double af = actor_.ForwardFlopsPerSample(), cf = critic_.ForwardFlopsPerSample();
  return (af + cf + 3 * cf) + (af + 2 * cf + 2 * af) / config_.policy_delay;
}

}  // namespace bsac::algo
