// Env steps per second of the vectorised pool against the raw MuJoCo loop, measured side by
// side (shared by bench/vecenv_bench.cc and `bsac bench`).
//
// One round: `steps` Pool::Step calls (E envs, T threads, random actions from a bank,
// autoreset included), then their replay on the raw loop: E mjData copied from the pool's envs,
// T plain std::threads each stepping its share, ctrl = the same actions, frame_skip x mj_step,
// and mj_resetData + the same reset state + mj_forward where the pool's episodes ended -- no
// pool, no observations, no rewards, no checks. Both sides simulate bit-identical states, and
// load from other processes hits both alike. The raw loop runs each env through the whole round
// before the next (one mjData hot in cache: the machine's limit); the "lockstep" replay steps all
// envs once per step as the pool must, separating the pool's own cost from the cache cost of
// stepping E envs together. Times are wall time, or the calling thread's CPU time when
// min(E, T) = 1 (that thread then does all the work).
#pragma once

#include <functional>
#include <memory>
#include <string>

namespace bsac::perf {

struct PoolRates {
  double pool_steps_per_s = 0;      // env steps (all envs) per second through the pool
  double raw_steps_per_s = 0;       // the same steps on the raw loop
  double raw_ratio = 0;             // pool rate / raw rate, median over rounds
  double raw_ratio_total = 0;       // over all rounds
  double lockstep_ratio = 0;        // pool rate / lockstep rate, median over rounds
  double env_steps = 0;             // measured env steps
  long long divergences = 0;        // episodes ended by MuJoCo warnings
};

class PoolProbe {
 public:
  PoolProbe(const std::string& task, int num_envs, int num_threads);
  ~PoolProbe();
  PoolProbe(const PoolProbe&) = delete;
  PoolProbe& operator=(const PoolProbe&) = delete;

  // Checks env 0 against a lone Env with its stream and warms up; "" or what went wrong.
  std::string Check();
  // Pool steps per round so that a round takes about 10 ms.
  int RoundSteps();
  // One round of `steps` pool steps; `pause` and `resume` (may be empty) bracket the replays.
  void Round(int steps, const std::function<void()>& pause = {},
             const std::function<void()>& resume = {});
  // Rounds until `seconds` of pool time have passed.
  void RunFor(double seconds);
  // The figures so far; "" in *error unless the replays ended in the pool's states.
  PoolRates Rates(std::string* error);
  int num_envs() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bsac::perf
