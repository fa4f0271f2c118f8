// Whole BSAC/SAC (and TD3/DDPG) updates and batch-1 actions on synthetic data of a task's sizes (shared by
// bench/update_bench.cc and `bsac bench`).
//
// The learner has the default networks (2 x 256) and settings; the replay holds 4096 random
// transitions and one fixed minibatch is reused (sampling is not what is measured). The flop
// count of an update is BsacLearner::UpdateFlopsPerSample (multiply-adds x 2 of every forward
// and backward pass) x batch.
#pragma once

#include <memory>
#include <string>

namespace bsac::perf {

class UpdateProbe {
 public:
  // obs_size, action_size: the task's; preset: a BSN preset name; variant: BSAC's "target-q"
  // or "v-network", or "td3" / "ddpg" (algo::Td3Learner over the preset's DAG actor);
  // shard_size: the learner's (0: its default).
  UpdateProbe(const std::string& preset, int obs_size, int action_size, int batch, int threads,
              const std::string& variant = "target-q", int shard_size = 0);
  ~UpdateProbe();
  UpdateProbe(const UpdateProbe&) = delete;
  UpdateProbe& operator=(const UpdateProbe&) = delete;

  // A few updates, checked finite; "" or what went wrong.
  std::string Check();
  void Update();
  double FlopsPerUpdate() const;
  // Updates for at least `seconds` of wall time; returns updates per second.
  double UpdatesPerSecond(double seconds);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The whole actor at batch 1 (BsacLearner::Act, deterministic, as when acting for one env), on
// a learner with `threads` threads (large actors split their forward over them), for the
// observation of `task` (a vecenv task name) 100 seeded random steps after a seeded reset. Real observations
// matter: the batch-1 product skips the weights of trailing zero inputs (Humanoid-v2/v3's 84
// zero contact forces).
class ActProbe {
 public:
  ActProbe(const std::string& preset, const std::string& task, int threads = 1);
  ~ActProbe();
  ActProbe(const ActProbe&) = delete;
  ActProbe& operator=(const ActProbe&) = delete;
  void Act();
  // Median over batches of calls of the wall time of one call, in microseconds, measured for
  // at least `seconds`.
  double Microseconds(double seconds);
  // The floor of a call: the same median for reading the actor's weight bytes once on one
  // thread at the full vector width (kernels::StreamSum over its parameters), warm as the
  // weights are between calls.
  double WeightStreamMicroseconds(double seconds);
  // A call's time over the floor's, the median over adjacent pairs of batches (50 calls, then 50
  // weight streams) for at least `seconds`: both halves of a pair see the same machine (clock,
  // neighbours' load), which drifts between two separate medians by more than the ratio's own
  // spread (the floor alone moved 1.3x between runs minutes apart on a shared Zen 5).
  double FloorRatio(double seconds);
  int64_t weight_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bsac::perf
