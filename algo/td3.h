// TD3 (Fujimoto et al. 2018) and DDPG ("OurDDPG" of the same paper: TD3 with one critic, no
// target smoothing and no delay) over a deterministic DAG actor: a one-node BSN is the usual
// actor, a BSN of several nodes the deterministic DAG of sub-policies (parents' actions feed
// children as in BSAC), which separates what the structure does from BSAC's entropy weighting.
//
// One update on a minibatch split into fixed shards (results do not depend on the thread count):
//   critic: a' = clip(mu'(s') + clip(sigma eps, -c, c), -1, 1)   (TD3; DDPG: a' = mu'(s'))
//           y = r + gamma (1 - terminated) min_i Q'_i(s', a')      (DDPG: the one Q')
//           L_Q = sum_i mean (Q_i(s, a) - y)^2
//   every policy_delay critic updates (DDPG: every one):
//   actor:  L_mu = -mean Q_1(s, mu(s));  targets: mu' <- (1 - tau) mu' + tau mu, the same for Q'
// Actions are in tanh space [-1, 1]; mu(s) is tanh of the actor's mean head (the DAG actor's
// log-std rows are unused and stay at their initial values).
// Exploration: uniform for random_steps, then clip(mu(s) + N(0, exploration_noise), -1, 1).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "algo/actor.h"
#include "algo/critic.h"
#include "algo/learner.h"
#include "algo/off_policy.h"
#include "algo/replay.h"
#include "algo/shard_arena.h"
#include "algo/thread_copies.h"
#include "kernels/adam.h"
#include "kernels/param_arena.h"

namespace bsac::algo {

struct Td3Config {
  std::string bsn = "sac";          // one node: plain TD3 / DDPG; a BSN: the deterministic DAG
  int batch = 256;
  int64_t replay_capacity = 1000000;
  int64_t random_steps = 25000;     // the reference implementation's start steps
  UpdateSchedule update_schedule = UpdateSchedule::kEveryStep;
  double updates_per_step = 1.0;
  int hidden = 256;
  double gamma = 0.99;
  double tau = 0.005;
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;
  double exploration_noise = 0.1;   // std of the Gaussian added to mu(s), tanh space
  double policy_noise = 0.2;        // target smoothing std (0: none)
  double noise_clip = 0.5;
  int policy_delay = 2;             // critic updates per actor and target update
  bool twin_critics = true;         // min of two target critics (DDPG: one critic)
  int shard_size = 0;               // 0: as BSAC's (BsacLearner::AutoShardSize)
  uint64_t seed = 0;                // the run's seed (not a table setting)
  std::string algorithm = "td3";    // the registry name it was made under (not a setting)
};

// The settings table of TD3 and DDPG (--algo td3, --algo ddpg: the same keys, other defaults).
const SettingsTable<Td3Config>& Td3SettingsTable();
Td3Config DdpgDefaults();

struct Td3Stats {
  double critic_loss = 0, actor_loss = 0, mean_q = 0;
};

class Td3Learner final : public OffPolicyLearner {
 public:
  Td3Learner(BsnSpec spec, int obs_size, std::vector<float> action_scale, Td3Config config,
             int threads, int num_envs = 0);
  ~Td3Learner() override;

  // One critic update (and, every policy_delay, the actor's and the targets'). `noise` (tests):
  // the smoothing noise eps [A x B] in node-segment rows, before scaling and clipping.
  Td3Stats Update(const ReplayBatch& batch, uint64_t update_index, const float* noise = nullptr);

  // Learner.
  std::string algorithm() const override { return config_.algorithm; }
  std::string Summary() const override;
  const Settings& settings() const override { return *settings_; }
  int obs_size() const override { return actor_.obs_size(); }
  int action_size() const override { return actor_.action_size(); }
  void Act(const float* obs, int count, bool deterministic, uint64_t stream,
           float* action) override;
  std::vector<MetricColumn> MetricColumns() const override;
  std::vector<double> Metrics() const override;
  void SetMetrics(const std::vector<double>& values) override;
  int64_t updates() const override { return updates_; }
  void set_updates(int64_t n) override { updates_ = n; }
  std::vector<NetworkRow> Networks() override;
  std::string StructureToml() const override { return actor_.spec().ToToml(); }
  std::vector<FileAttribute> StructureAttributes() const override;

  const DagActor& actor() const { return actor_; }
  const Td3Config& config() const { return config_; }
  kernels::ParamArena& actor_params() { return actor_params_; }
  kernels::ParamArena& critic_params() { return critic_params_; }
  kernels::ParamArena& actor_target_params() { return actor_target_params_; }
  kernels::ParamArena& critic_target_params() { return critic_target_params_; }
  kernels::Adam& actor_optimizer() { return actor_opt_; }
  kernels::Adam& critic_optimizer() { return critic_opt_; }
  // Multiply-adds x 2 of one update per sample, the actor's part counted every update.
  double UpdateFlopsPerSample() const;

 private:
  struct Shard;
  int ShardSize(int batch) const;
  void RunShards(int batch, const std::function<void(Shard&, int begin, int size)>& fn);
  // The step of `net` on the shards' gradients (ThreadCopies::Step: with copies every thread
  // steps its own, and the buffers are zeroed by their next RunShards).
  enum Net { kActor, kCritic };
  void Step(Net net, std::vector<float> Shard::*grads, int shards);

  Td3Config config_;
  DagActor actor_;
  Critic critic_;
  kernels::ParamArena actor_params_, actor_target_params_, critic_params_, critic_target_params_;
  kernels::Adam actor_opt_, critic_opt_;
  int64_t updates_ = 0;
  std::vector<std::unique_ptr<Shard>> shards_;
  std::vector<float*> grad_parts_;
  ShardArena arena_;
  ThreadCopies copies_;  // per-thread copies of the actor and the critic, with their targets
  std::vector<std::vector<float> Shard::*> stale_grads_;  // for RunShards to zero
  DagActor::Workspace act_ws_;
  std::vector<float> act_noise_;
  ActColumns act_columns_;  // batch-1 copies of the actor's few-input weights
  std::unique_ptr<Settings> settings_;
  Td3Stats last_;
  void UpdateFromReplay(const ReplayBatch& batch, uint64_t update_index) override {
    last_ = Update(batch, update_index);
  }
};

}  // namespace bsac::algo
