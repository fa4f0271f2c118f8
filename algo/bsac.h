// The BSAC learner: soft actor-critic over a BSN actor (SAC is the one-node BSN).
//
// One update, on a minibatch split into fixed shards (results do not depend on the thread
// count; shard gradients are summed in shard order):
//   critic: y = k r + gamma (1 - terminated) (min_i Q'_i(s', a') - sum_n c_n log pi_n(a'_n | s', pa)),
//           a' ~ pi(s');   L_Q = mean (Q1(s, a) - y)^2 + mean (Q2(s, a) - y)^2   (k: reward scale)
//   actor:  L_pi = mean (sum_n c_n log pi_n(a_n | s, pa) - min_i Q_i(s, a)),  a ~ pi(s) (reparam.)
//   temperature: L_alpha = -mean log(alpha) (log pi + target entropy)   (per node with per-node)
//   targets: Q' <- (1 - tau) Q' + tau Q
// Entropy weights c_n: kMean (the paper): alpha / m for every node; kSum: alpha; kPerNode: alpha_n,
// each tuned to its own target entropy -|A_n|. With kMean and kSum alpha is tuned to -|A|.
//
// Variant kValueNetwork (the paper's Eqs. 6-8, SAC v1 as in the reference repository): a state
// value V(s) with a target V'(s) replaces the target critics:
//   value:  L_V = mean (V(s) - (min_i Q_i(s, a) - sum_n c_n log pi_n(a_n | s, pa)))^2, a ~ pi(s)
//   critic: y = k r + gamma (1 - terminated) V'(s')   (k: reward scale)
//   actor as above, through the critics after their step; V' <- (1 - tau) V' + tau V.
// The value and critic losses both use the networks before this update's steps; V learns at
// critic_lr. The paper's settings (k = 2, temperature fixed at 1: auto_alpha false) are the
// engine's defaults for this variant (engine/config.h); BsacConfig's are SAC v2's.
#pragma once

#include <cstdint>
#include <functional>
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

enum class EntropyWeighting { kMean, kSum, kPerNode };
EntropyWeighting ParseEntropyWeighting(const std::string& name);  // "mean", "sum", "per-node"
std::string ToString(EntropyWeighting weighting);

enum class Variant { kTargetQ, kValueNetwork };
// Where the target entropy -|A| is met: in the env's action units (log-probabilities include
// the log-Jacobian of the action scale), or in tanh space [-1, 1] (softlearning, SB3, Spinning
// Up). They differ only where the action scale is not 1 (Humanoid: 0.4).
enum class EntropySpace { kEnv, kSquashed };
Variant ParseVariant(const std::string& name);  // "target-q", "v-network"
std::string ToString(Variant variant);

struct BsacConfig {
  // What to learn from (the Learner interface's collection side).
  std::string bsn = "hopper-3p";   // BSN preset name or TOML spec file
  int batch = 256;                 // minibatch size
  int64_t replay_capacity = 1000000;
  int64_t random_steps = 5000;     // uniform-random actions before learning starts
  UpdateSchedule update_schedule = UpdateSchedule::kEveryStep;
  double updates_per_step = 1.0;   // gradient updates per env step once learning started
  int hidden = 256;
  double gamma = 0.99;
  double tau = 0.005;
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;
  double alpha_lr = 3e-4;
  double max_grad_norm = 0.0;      // 0: no clipping
  EntropyWeighting weighting = EntropyWeighting::kMean;
  EntropySpace entropy_space = EntropySpace::kEnv;
  Variant variant = Variant::kTargetQ;
  double reward_scale = 1.0;       // rewards are multiplied by this in the critic target
  bool auto_alpha = true;
  double initial_alpha = 1.0;
  // Samples per shard; fixed, whatever the thread count. 0: AutoShardSize(batch).
  int shard_size = 0;
  kernels::LogStdBounds log_std{};
  uint64_t seed = 0;
};

struct UpdateStats {
  double critic_loss = 0;          // L_Q
  double actor_loss = 0;           // L_pi
  double alpha_loss = 0;
  double value_loss = 0;           // L_V (kValueNetwork only)
  double mean_q = 0;               // mean of Q1(s, a) over the batch
  std::vector<double> alpha;       // one, or one per node (kPerNode)
  std::vector<double> entropy;     // per node, -mean log pi_n, in node order of the spec
};

// Noise of one update given from outside (tests against other implementations): [A x B] each,
// rows in the actor's node-segment layout. By default the learner draws its own. next_action
// draws a' ~ pi(s') for the critic target; with kValueNetwork it draws a ~ pi(s) for the value
// target instead.
struct UpdateNoise {
  const float* next_action = nullptr;
  const float* policy_action = nullptr;
};

// The settings table of BSAC and SAC (--algo bsac); v-network implies its reward scale and fixed
// temperature.
const SettingsTable<BsacConfig>& BsacSettingsTable();

class BsacLearner final : public OffPolicyLearner {
 public:
  // action_scale[A]: half ranges of the task's action bounds. threads: oneTBB arena size.
  // Without num_envs the learner only updates from given batches (Update); with it, it keeps a
  // replay of config.replay_capacity for Observe and Learn.
  BsacLearner(BsnSpec spec, int obs_size, std::vector<float> action_scale, BsacConfig config,
              int threads, int num_envs = 0);
  ~BsacLearner() override;

  // Learner.
  std::string algorithm() const override { return "bsac"; }
  std::string Summary() const override;
  const Settings& settings() const override { return *settings_; }
  int obs_size() const override { return actor_.obs_size(); }
  int action_size() const override { return actor_.action_size(); }
  std::vector<MetricColumn> MetricColumns() const override;
  std::vector<double> Metrics() const override;
  void SetMetrics(const std::vector<double>& values) override;
  std::vector<NetworkRow> Networks() override;
  std::vector<FileAttribute> Attributes() const override;
  std::vector<Identity> Identities() const override;
  std::string StructureToml() const override { return actor_.spec().ToToml(); }
  std::vector<FileAttribute> StructureAttributes() const override;
  const UpdateStats& last_stats() const { return last_stats_; }

  // One gradient update of critics, actor and temperature on `batch`; `update_index` seeds its
  // noise, so that an update is a pure function of the state, the batch and the index.
  UpdateStats Update(const ReplayBatch& batch, uint64_t update_index,
                     const UpdateNoise* noise = nullptr);

  // Actions in tanh space, batch-major action[E x A], for obs[E x O]. Stochastic actions draw
  // their noise from (seed, stream); deterministic ones are tanh(mean). For one env (E = 1) with
  // more than one thread, an actor whose weights overflow one core's L2 and 1 MB (SplitActWeights)
  // runs its forward over the arena's threads (DagActor::ForwardSplit), each core reading its
  // share from its own L2: the same actions, bit for bit.
  void Act(const float* obs, int count, bool deterministic, uint64_t stream,
           float* action) override;
  // Floats of actor weights from which Act splits: this machine's L2 per core, at least 1 MB
  // (also when the system does not say), / 4 bytes.
  static int64_t SplitActWeights();
  // Tasks of the last Act's forward (1: not split).
  int ActTasks() const { return act_plan_.tasks; }

  // The default shard size: 128 samples up to batch 512, a quarter of the batch (in multiples of
  // 16) above: bigger products run closer to SGEMM's peak (measured: docs/bench-log/), and four
  // shards still feed 2-4 threads.
  static int AutoShardSize(int batch);
  int ShardSize(int batch) const {
    return config_.shard_size > 0 ? config_.shard_size : AutoShardSize(batch);
  }
  int ShardCount(int batch) const { return (batch + ShardSize(batch) - 1) / ShardSize(batch); }

  const DagActor& actor() const { return actor_; }
  const BsacConfig& config() const { return config_; }
  // The networks' parameters and their optimiser state, for checkpoints and tests.
  kernels::ParamArena& actor_params() { return actor_params_; }
  kernels::ParamArena& critic_params() { return critic_params_; }
  kernels::ParamArena& critic_target_params() { return critic_target_params_; }  // empty with V
  // kValueNetwork only (empty arenas otherwise).
  kernels::ParamArena& value_params() { return value_params_; }
  kernels::ParamArena& value_target_params() { return value_target_params_; }
  kernels::Adam& value_optimizer() { return value_opt_; }
  std::vector<float>& log_alpha() { return log_alpha_; }
  kernels::Adam& actor_optimizer() { return actor_opt_; }
  kernels::Adam& critic_optimizer() { return critic_opt_; }
  kernels::Adam& alpha_optimizer() { return alpha_opt_; }
  int64_t updates() const override { return updates_; }
  void set_updates(int64_t n) override { updates_ = n; }
  // The temperatures' target entropies (one, or one per node in evaluation order), in the env's
  // action units.
  const std::vector<float>& target_entropy() const { return target_entropy_; }
  // Current entropy weights c_n, in evaluation order.
  std::vector<float> EntropyWeights() const;
  // Multiply-adds x 2 of one update per sample (forward and backward of every pass).
  double UpdateFlopsPerSample() const;

 private:
  struct Shard;
  void RunShards(int batch, const std::function<void(Shard&, int begin, int size)>& fn);
  // The optimiser's step of `net` on the sum of the shards' gradients, summed in shard order
  // into the arena's gradient, with its target (when `with_target`) Polyak-averaged toward the
  // new parameters in the same pass (ThreadCopies::Step: with copies every thread steps its
  // own, and the shards' buffers are zeroed by their next RunShards).
  void StepOnShards(int net, std::vector<float> Shard::*grads, int shards, bool with_target);
  // The critic step (and with kValueNetwork the value step); fills the critic part of stats.
  void UpdateCritic(const ReplayBatch& batch, uint64_t update_index, const UpdateNoise* noise,
                    const std::vector<float>& c, UpdateStats& stats);
  // L_Q against the shard's targets sh.target; critic gradients into sh.critic_grad.
  void CriticLossAndBackward(Shard& sh, const float* critic, const ReplayBatch& batch,
                             const float* obs, int begin, int size, float inv_b);

  BsacConfig config_;
  DagActor actor_;
  Critic critic_;
  Critic value_;                   // kValueNetwork: V(s), one head, no action input
  kernels::ParamArena actor_params_, critic_params_, critic_target_params_;
  kernels::ParamArena value_params_, value_target_params_;
  std::vector<float> log_alpha_;
  std::vector<float> target_entropy_;
  kernels::Adam actor_opt_, critic_opt_, alpha_opt_, value_opt_;
  int64_t updates_ = 0;
  std::vector<std::unique_ptr<Shard>> shards_;
  std::vector<float*> grad_parts_;  // StepOnShards' list of the shards' gradient buffers
  std::unique_ptr<ShardArena> arena_;
  // Per-thread copies of the trained networks (kActor, kCritic, kValue), with more than one
  // thread; the shards' gradient buffers that a copied step left for RunShards to zero.
  enum Net { kActor, kCritic, kValue };
  ThreadCopies copies_;
  std::vector<std::vector<float> Shard::*> stale_grads_;
  DagActor::Workspace act_ws_;
  std::vector<float> act_noise_;
  DagActor::SplitPlan act_plan_;  // batch-1 forward over the arena's threads
  ActColumns act_columns_;        // batch-1 copies of the actor's few-input weights
  // Collection (num_envs > 0).
  std::unique_ptr<Settings> settings_;
  UpdateStats last_stats_;
  void UpdateFromReplay(const ReplayBatch& batch, uint64_t update_index) override {
    last_stats_ = Update(batch, update_index);
  }
};

}  // namespace bsac::algo
