#include "algo/shard_arena.h"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>

#include "common/tsan.h"

namespace bsac::algo {

struct ShardArena::Impl {
  explicit Impl(int threads) : arena(threads) {}
  tbb::task_arena arena;
};

ShardArena::ShardArena(int threads) : impl_(std::make_unique<Impl>(std::max(1, threads))) {}
ShardArena::~ShardArena() = default;

int ShardArena::threads() const { return impl_->arena.max_concurrency(); }

void ShardArena::ForEach(int count, const std::function<void(int)>& fn) {
  ForkJoin edges;
  edges.Spawning();
  impl_->arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, count, 1),
        [&](const tbb::blocked_range<int>& r) {
          edges.TaskBegins();
          for (int i = r.begin(); i != r.end(); ++i) fn(i);
          edges.TaskEnds();
        },
        tbb::static_partitioner());
  });
  edges.Joined();
}

void ShardArena::Ranges(int64_t n, const std::function<void(int64_t, int64_t)>& fn) {
  constexpr int64_t kGrain = 32768;  // elements per range: well above a task's overhead
  if (threads() == 1 || n <= kGrain) {
    fn(0, n);
    return;
  }
  ForkJoin edges;
  edges.Spawning();
  impl_->arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int64_t>(0, n, kGrain),
        [&](const tbb::blocked_range<int64_t>& r) {
          edges.TaskBegins();
          fn(r.begin(), r.end());
          edges.TaskEnds();
        },
        tbb::static_partitioner());
  });
  edges.Joined();
}

kernels::Adam::RangeRunner ShardArena::Runner() {
  return [this](int64_t n, const std::function<void(int64_t, int64_t)>& fn) { Ranges(n, fn); };
}

}  // namespace bsac::algo
