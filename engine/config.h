// The run configuration of `bsac train`: every setting with its default, read from a TOML file
// and overridden by flags, written back into the run folder as the resolved configuration.
#pragma once

#include <cstdint>
#include <string>

#include "algo/bsac.h"

namespace bsac::engine {

struct RunConfig {
  // What to train.
  std::string env = "Hopper-v2";
  std::string bsn = "hopper-3p";      // preset name or TOML spec file
  int64_t steps = 1000000;            // env steps in total (all envs together)
  uint64_t seed = 0;
  std::string out = "runs/hopper-bsac";

  // Collection.
  int envs = 1;                       // E, environments stepped together
  int threads = 0;                    // T, 0: all cores
  double updates_per_step = 1.0;      // gradient updates per env step
  int64_t random_steps = 5000;        // uniform-random actions before learning starts
  bool truncation_as_termination = false;  // the reference repository's behaviour

  // Learner (algo::BsacConfig).
  int hidden = 256;
  int batch = 256;
  int64_t replay_capacity = 1000000;
  double gamma = 0.99;
  double tau = 0.005;
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;
  double alpha_lr = 3e-4;
  std::string entropy_weighting = "mean";  // mean (the paper), sum, per-node
  // target-q (SAC v2: twin target critics) or v-network (the paper's Eqs. 6-8: a state value and
  // its target). v-network changes the defaults of reward_scale to 2 and auto_alpha to false
  // (the reference repository's); values given in the file or as flags still win.
  std::string variant = "target-q";
  double reward_scale = 1.0;
  bool auto_alpha = true;
  double initial_alpha = 1.0;
  double max_grad_norm = 0.0;
  int shard_size = 0;  // 0: 128, or a quarter of the batch above 512 (BsacLearner::AutoShardSize)

  // Evaluation, checkpoints, output.
  int64_t eval_every = 5000;
  int eval_episodes = 10;
  int keep_checkpoints = 3;
  bool save_replay = true;            // replay dump with each checkpoint, for exact resume
  double log_every_seconds = 10.0;    // plain log lines without a terminal
  int verbosity = 1;                  // 0 quiet, 1 normal, 2 verbose

  // Throws std::invalid_argument naming the setting when a value is out of range.
  void Validate() const;
  algo::BsacConfig LearnerConfig() const;
  int ResolvedThreads() const;
};

// The defaults of a variant: RunConfig{} with variant's changes (see `variant`).
RunConfig DefaultsFor(const std::string& variant);

// Reads `text` (TOML) over `config`: keys as the field names above; unknown keys are errors
// that list the known ones. `source` names the file in messages.
void ApplyToml(const std::string& text, const std::string& source, RunConfig& config);
// The configuration as TOML, every key written.
std::string ToToml(const RunConfig& config);

}  // namespace bsac::engine
