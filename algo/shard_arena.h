// A oneTBB arena for a learner's fixed shards: the same split whatever the thread count, so that
// results do not depend on it (reductions over shards happen in shard order, by the caller).
// Because they do not, an adaptive arena may run any call on one thread instead of all of its
// threads: on a machine where another process holds a core, one thread can beat two waiting
// for each other at every barrier (docs/reliability.md). ThreadGovernor decides.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

#include "kernels/adam.h"

namespace bsac::algo {

// Chooses between one thread and all of them from measured call times: in each period of
// `period` calls, the last 2 x `window` are timed, first at the current choice, then at the
// other; the other is kept when it was more than 5% faster. Deterministic given the times.
class ThreadGovernor {
 public:
  ThreadGovernor(int threads, int64_t period = 8192, int64_t window = 256);
  // Threads for the next call (1 or threads).
  int Next() const;
  // The call just made with Next() threads took `seconds`.
  void Record(double seconds);
  int chosen() const { return chosen_; }
  int64_t switches() const { return switches_; }

 private:
  int threads_, chosen_;
  int64_t period_, window_, call_ = 0, switches_ = 0;
  double current_ = 0, other_ = 0;
};

class ShardArena {
 public:
  // adaptive: let a ThreadGovernor run calls on one thread when that is faster (the default of
  // SetAdaptiveDefault when not given; off unless the program turns it on).
  explicit ShardArena(int threads);
  ShardArena(int threads, bool adaptive, int64_t period = 8192, int64_t window = 256);
  ~ShardArena();
  // The process-wide default for arenas made after the call (the trainer's `adapt_threads`),
  // with the governor's period and window in calls (tests shorten them).
  static void SetAdaptiveDefault(bool adaptive, int64_t period = 8192, int64_t window = 256);
  int threads() const;
  // Threads the next call runs on (threads(), or 1 while the governor prefers one).
  int active_threads() const;
  int64_t thread_switches() const;
  // fn(i) for every i in [0, count), statically partitioned over the threads.
  void ForEach(int count, const std::function<void(int)>& fn);
  // The calling thread's slot in [0, threads()): 0 outside the arena's parallel calls.
  int Slot() const;
  // fn(slot) once for every slot in [0, count), count <= threads(), on that many threads at once;
  // each thread takes its own slot first, so that per-thread data stays with the thread that
  // uses it in ForEach. While the governor prefers one thread the slots run one after the
  // other, or, with `first_alone`, slot 0 alone. Returns the number of slots that ran.
  int ForEachSlot(int count, const std::function<void(int slot)>& fn, bool first_alone = false);
  // fn over [0, n) in fixed ranges, for element-wise passes whose results do not depend on the
  // split (gradient sums, Adam, Polyak).
  void Ranges(int64_t n, const std::function<void(int64_t, int64_t)>& fn);
  kernels::Adam::RangeRunner Runner();

 private:
  struct Impl;
  // fn(i) for i in [0, count) on the arena's threads, statically partitioned.
  void Parallel(int count, const std::function<void(int)>& fn);
  std::unique_ptr<Impl> impl_;
};

}  // namespace bsac::algo
