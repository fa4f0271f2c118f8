// The trainer: collect with the pool, let the learner learn, evaluate, write metrics, pictures
// and checkpoints. It reaches the algorithm only through algo::Learner and its registry entry.
//
// Data flow of one iteration (E envs), the named steps of Loop:
//   Collect:  obs[E x O] -> Learner::Explore (warm-up or policy, tanh space) -> scale to the
//             task's bounds -> Pool::Step -> Learner::Observe
//   Learn:    Learner::Learn (the updates due by now; a non-finite loss stops the run)
//   Record:   finished training episodes -> metrics.csv
//   Evaluate and save, every eval_every steps: deterministic evaluation, metrics.csv,
//             learning_curve.png, checkpoint (and replay dump)
//   Stop:     on SIGINT/SIGTERM, a checkpoint and the resume command; when a file cannot be
//             written (disk full), the run stops with the last checkpoint intact (exit 4)
// Every random draw is a pure function of (seed, step or update index), so a run is
// reproducible for a given seed and thread count, and resumable exactly from a checkpoint with
// its replay dump.
#pragma once

#include <cstdio>
#include <memory>
#include <string>

#include "engine/config.h"
#include "engine/policy.h"

namespace bsac::engine {

// Exit codes of Run().
inline constexpr int kExitDone = 0;       // finished, or stopped by a signal with a checkpoint
inline constexpr int kExitDiverged = 3;   // NaN or infinity in a loss or the parameters
inline constexpr int kExitWriteFailed = 4;  // a checkpoint, dump or metrics row could not be
                                            // written (disk full, folder not writable)

class Trainer {
 public:
  // Checks the configuration, the task and the algorithm's settings (e.g. the BSN) against each
  // other; throws std::invalid_argument with what to change. Creates nothing yet.
  // `structure_toml`: the structure (BSN) a checkpoint carries, so that resuming never depends
  // on a spec file that may have moved or changed; empty: from the settings.
  Trainer(RunConfig config, std::FILE* log, const std::string& structure_toml = "");
  ~Trainer();

  // A new run into config.out (which must not hold a run already).
  int Run();
  // Continues the run in `run_dir` from its latest checkpoint to its planned steps, or to
  // `steps` (> 0) env steps, which become its planned steps in config.toml: a finished run is
  // extended, and every step before the old budget stays as it was (an algorithm whose settings
  // tie it to its budget, PPO's annealed learning rate, is refused).
  static int Resume(const std::string& run_dir, std::FILE* log, int threads_override = 0,
                    int64_t steps = 0);

  const RunConfig& config() const;
  // Steps and updates of this session's learning phase (after the random steps) and the wall
  // time of those iterations (acting, stepping, storing, updating; not evaluations, metrics,
  // pictures or checkpoints): the end-to-end training rate `bsac bench` reports. learn_seconds:
  // the part in the learner's updates (the rest acts, steps the envs and stores transitions).
  struct Throughput {
    double seconds = 0, learn_seconds = 0;
    int64_t env_steps = 0, updates = 0;
  };
  const Throughput& throughput() const;

  struct State;  // defined in trainer.cc

 private:
  std::unique_ptr<State> s_;
  int Loop();
  int Iterate();             // the loop's body; throws WriteFailure
  void Build();
  void OpenOutputs();
  // Appends this session to sessions.toml (engine/provenance.h) and logs its notes.
  void NoteSession(const std::string& action);
  void Collect();
  bool Learn();              // false: diverged (reported)
  void RecordEpisodes();
  bool EvaluateAndSave();    // false: diverged (reported)
  int Stop();
  int Finish();
  // Writes checkpoint (and replay dump) for the current state; throws WriteFailure.
  void Checkpoint();
  int WriteFailed(const std::string& what);  // reports, returns kExitWriteFailed
  void Restore(const std::string& checkpoint);
};

}  // namespace bsac::engine
