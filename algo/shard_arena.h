// A oneTBB arena for a learner's fixed shards: the same split whatever the thread count, so that
// results do not depend on it (reductions over shards happen in shard order, by the caller).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

#include "kernels/adam.h"

namespace bsac::algo {

class ShardArena {
 public:
  explicit ShardArena(int threads);
  ~ShardArena();
  int threads() const;
  // fn(i) for every i in [0, count), statically partitioned over the threads.
  void ForEach(int count, const std::function<void(int)>& fn);
  // fn over [0, n) in fixed ranges, for element-wise passes whose results do not depend on the
  // split (gradient sums, Adam, Polyak).
  void Ranges(int64_t n, const std::function<void(int64_t, int64_t)>& fn);
  kernels::Adam::RangeRunner Runner();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bsac::algo
