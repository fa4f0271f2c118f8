// The trainer: collect with the pool, learn from the replay, evaluate, write metrics, pictures
// and checkpoints.
//
// Data flow of one iteration (E envs):
//   obs[E x O] -> actions (uniform before learning starts, else BsacLearner::Act) -> scale to
//   the task's bounds -> Pool::Step -> ReplayBuffer::Add -> updates_per_step * E x
//   (ReplayBuffer::Sample -> BsacLearner::Update) -> every eval_every steps: Evaluate,
//   metrics.csv, learning_curve.png, checkpoint.
// Every random draw is a pure function of (seed, step or update index), so a run is
// reproducible for a given seed and thread count, and resumable exactly from a checkpoint with
// its replay dump.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "engine/config.h"

namespace bsac::engine {

struct EvalResult {
  std::vector<double> returns, lengths;
  double mean = 0, std = 0, min = 0, max = 0, mean_length = 0;
};

// Exit codes of Run().
inline constexpr int kExitDone = 0;       // finished, or stopped by a signal with a checkpoint
inline constexpr int kExitDiverged = 3;   // NaN or infinity in a loss or the parameters

// The policy of a checkpoint (for `bsac rollout`), on `task` (empty: the checkpoint's task),
// its exploration noise seeded with `seed`.
std::unique_ptr<algo::BsacLearner> LoadPolicy(const std::string& checkpoint, const std::string& task,
                                              uint64_t seed, int threads);

// `bsac eval`: loads a checkpoint and evaluates its deterministic policy on `episodes` episodes
// of `task` (empty: the checkpoint's task).
EvalResult EvaluateCheckpoint(const std::string& checkpoint, int episodes, const std::string& task,
                              uint64_t seed, int threads);

class Trainer {
 public:
  // Checks the configuration, the task and the BSN against each other; throws
  // std::invalid_argument with what to change. Creates nothing yet. The BSN is config.bsn (a
  // preset or a spec file), or `bsn_toml` when given: the spec a checkpoint carries, so that
  // resuming or evaluating never depends on a spec file that may have moved or changed.
  Trainer(RunConfig config, std::FILE* log, const std::string& bsn_toml = "");
  ~Trainer();

  // A new run into config.out (which must not hold a run already).
  int Run();
  // Continues the run in `run_dir` from its latest checkpoint to its planned steps.
  static int Resume(const std::string& run_dir, std::FILE* log, int threads_override = 0);

  const RunConfig& config() const;
  // Steps and updates of this session's learning phase (after the random steps) and the wall
  // time of those iterations (acting, stepping, storing, updating; not evaluations, metrics,
  // pictures or checkpoints): the end-to-end training rate `bsac bench` reports.
  struct Throughput {
    double seconds = 0;
    int64_t env_steps = 0, updates = 0;
  };
  const Throughput& throughput() const;
  // Deterministic evaluation of the current actor on `episodes` fresh episodes.
  EvalResult Evaluate(int episodes, uint64_t eval_index);

  struct State;  // defined in trainer.cc

 private:
  friend EvalResult EvaluateCheckpoint(const std::string&, int, const std::string&, uint64_t, int);
  friend std::unique_ptr<algo::BsacLearner> LoadPolicy(const std::string&, const std::string&,
                                                       uint64_t, int);
  std::unique_ptr<State> s_;
  int Loop();
  // Writes checkpoint (and replay dump) for the current state; `session_seconds` of this session.
  void Checkpoint(double session_seconds);
};


}  // namespace bsac::engine
