// PPO (Schulman et al. 2017) with the defaults of the well-known MuJoCo setups (CleanRL's
// ppo_continuous_action, Stable-Baselines3's PPO):
//
// Collection (E envs, T = rollout_steps / E steps each per iteration):
//   x = clip((obs - mu_obs) / sqrt(var_obs + 1e-8), -obs_clip, obs_clip)   (running statistics,
//       updated with every observation the envs return before the policy sees it)
//   u ~ N(mean(x), exp(log_std)^2), in env units about the middle of the bounds; the env gets
//       clip(u); log pi(u | x) and V(x) are stored with x and u
//   r' = clip(r / sqrt(var_ret + 1e-8), -reward_clip, reward_clip), var_ret the running
//       variance of each env's discounted return G = gamma G + r (zeroed at episode ends);
//       a truncated episode adds gamma V(x_final) to its last r' (its true final observation)
// Update, once T steps per env are stored:
//   GAE(gamma, lambda) advantages A over the rollout, returns R = A + V
//   epochs x minibatches: shuffled minibatches; per minibatch, with A normalised in it,
//     ratio = exp(log pi_new(u) - log pi_old(u))
//     L = mean max(-A ratio, -A clip(ratio, 1 - c, 1 + c))
//         + value_coef 0.5 mean max((V - R)^2, (V_old + clip(V - V_old, -c, c) - R)^2)
//         - entropy_coef mean H[pi]
//     global gradient-norm clip, Adam (eps 1e-5) with the learning rate annealed linearly to 0
//     over the run's iterations
//   Policy and value: separate 2 x 64 tanh networks, orthogonal initialisation (gains sqrt(2),
//   0.01 for the policy mean, 1 for the value), a state-independent log-std starting at 0.
//
// Everything random is a pure function of the seed: the exploration noise of env step t, the
// shuffle of iteration k. Normalisation statistics and the partly filled rollout are learner
// state (StateArrays), so that a resumed run continues exactly.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "algo/learner.h"
#include "algo/mlp.h"
#include "algo/running_stats.h"
#include "algo/settings.h"
#include "kernels/adam.h"
#include "kernels/param_arena.h"

namespace bsac::algo {

struct PpoConfig {
  int64_t rollout_steps = 2048;     // env steps per iteration, all envs together
  int epochs = 10;
  int minibatches = 32;
  double gamma = 0.99;
  double gae_lambda = 0.95;
  double clip_range = 0.2;
  bool clip_value_loss = true;      // CleanRL's default (SB3: off)
  double value_coef = 0.5;
  double entropy_coef = 0.0;
  double max_grad_norm = 0.5;
  double lr = 3e-4;
  bool anneal_lr = true;
  double adam_eps = 1e-5;
  int hidden = 64;
  double init_log_std = 0.0;
  bool normalize_advantages = true;
  bool normalize_observations = true;
  double obs_clip = 10.0;
  bool normalize_rewards = true;
  double reward_clip = 10.0;
  double target_kl = 0.0;           // > 0: stop an iteration's epochs once approx KL exceeds it
  uint64_t seed = 0;                // the run's (not table settings)
  int64_t total_steps = 0;
};

const SettingsTable<PpoConfig>& PpoSettingsTable();

struct PpoStats {
  double policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_fraction = 0;
  double explained_variance = 0, learning_rate = 0, action_std = 0;
};

class PpoLearner final : public Learner {
 public:
  // num_envs 0: acting only (no rollout; checkpoints are read for their policy alone).
  PpoLearner(int obs_size, std::vector<float> action_scale, PpoConfig config, int num_envs);
  ~PpoLearner() override;

  // Learner.
  std::string algorithm() const override { return "ppo"; }
  std::string Summary() const override;
  const Settings& settings() const override { return *settings_; }
  int obs_size() const override { return obs_size_; }
  int action_size() const override { return action_size_; }
  void Act(const float* obs, int count, bool deterministic, uint64_t stream,
           float* action) override;
  void Explore(const float* obs, int count, int64_t step, float* action) override;
  int64_t learning_starts() const override { return 0; }
  void Observe(const Transitions& t) override;
  void Learn(int64_t steps) override;
  std::vector<MetricColumn> MetricColumns() const override;
  std::vector<double> Metrics() const override;
  void SetMetrics(const std::vector<double>& values) override;
  int64_t updates() const override { return updates_; }
  void set_updates(int64_t n) override { updates_ = n; }
  std::vector<NetworkRow> Networks() override;
  std::vector<FileAttribute> Attributes() const override;
  std::vector<StateArray> StateArrays() override;

  // One iteration's update on the stored rollout (which must be full), with `next_obs` [E x O]
  // the raw observations after its last step. `order` (tests): the sample order of each epoch
  // (epochs x N indices) instead of the seeded shuffle.
  void Update(const float* next_obs, const std::vector<int64_t>* order = nullptr);

  // Normalised observations x[count x O] of raw obs (current statistics, not updated).
  void NormalizeObservations(const float* obs, int count, float* x) const;
  // Deterministic (mean) actions in env units about the middle of the bounds, unclipped.
  void PolicyMean(const float* x, int count, float* mean);
  void Values(const float* x, int count, float* value);

  const PpoConfig& config() const { return config_; }
  const PpoStats& stats() const { return last_; }
  int64_t iterations() const { return iterations_; }
  int steps_per_env() const { return steps_per_env_; }
  int64_t filled() const { return filled_; }
  kernels::ParamArena& actor_params() { return actor_params_; }
  kernels::ParamArena& critic_params() { return critic_params_; }
  const RunningMeanStd& obs_stats() const { return obs_stats_; }
  const RunningMeanStd& return_stats() const { return return_stats_; }

  // The rollout, index t * E + e (t the step within the iteration, e the env): normalised
  // observations [N x O], the sampled actions u [N x A], log pi_old(u), V_old, the rewards as
  // learnt from (scaled, truncation bootstrap added) and whether the episode ended at that step.
  struct Rollout {
    std::vector<float> obs, action, log_prob, value, reward, ended;
    std::vector<float> advantage, returns;  // of the last update
  };
  Rollout& rollout() { return rollout_; }
  // GAE over the stored rollout given V(x) of the observations after its last step [E].
  void ComputeAdvantages(const float* next_value);

 private:
  void ScheduleLearningRate();
  void Minibatch(const int64_t* index, int size, double* kl, double* clipped);

  PpoConfig config_;
  int obs_size_ = 0, action_size_ = 0, num_envs_ = 0, steps_per_env_ = 0;
  std::vector<float> action_scale_;
  TanhMlp actor_, critic_;
  kernels::ParamArena actor_params_, critic_params_;
  int log_std_ = 0;                       // index of actor/log_std in actor_params_
  kernels::Adam actor_opt_, critic_opt_;
  RunningMeanStd obs_stats_, return_stats_;
  std::vector<double> returns_;           // [E] discounted return of each env's episode
  Rollout rollout_;
  int64_t filled_ = 0;                    // steps per env stored in the current rollout
  int64_t iterations_ = 0;
  int64_t updates_ = 0;                   // minibatch gradient steps
  std::vector<float> next_obs_;           // [E x O] raw, after the last Observe
  PpoStats last_;
  std::unique_ptr<Settings> settings_;

  // Scratch.
  TanhMlp::Workspace actor_ws_, critic_ws_;        // acting: E rows, or one final observation
  TanhMlp::Workspace mb_actor_ws_, mb_critic_ws_;  // minibatches
  std::vector<float> x_, noise_, mean_, value_;
  std::vector<float> mb_obs_, mb_action_;
  std::vector<double> reward_, dlog_std_;  // one step's rewards; a minibatch's log-std gradient
};

}  // namespace bsac::algo
