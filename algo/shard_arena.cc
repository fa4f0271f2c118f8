#include "algo/shard_arena.h"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>

#include "common/tsan.h"

namespace bsac::algo {

ThreadGovernor::ThreadGovernor(int threads, int64_t period, int64_t window)
    : threads_(std::max(1, threads)),
      chosen_(threads_),
      period_(std::max<int64_t>(period, 4 * window)),
      window_(std::max<int64_t>(window, 1)) {}

int ThreadGovernor::Next() const {
  if (threads_ == 1) return 1;
  const int other = chosen_ == 1 ? threads_ : 1;
  return call_ % period_ >= period_ - window_ ? other : chosen_;
}

void ThreadGovernor::Record(double seconds) {
  if (threads_ == 1) return;
  const int64_t at = call_ % period_;
  if (at >= period_ - 2 * window_ && at < period_ - window_) current_ += seconds;
  if (at >= period_ - window_) other_ += seconds;
  if (at == period_ - 1) {
    if (other_ < 0.95 * current_) {
      chosen_ = chosen_ == 1 ? threads_ : 1;
      ++switches_;
    }
    current_ = other_ = 0;
  }
  ++call_;
}

namespace {
std::atomic<bool> g_adaptive_default{false};
std::atomic<int64_t> g_period{8192}, g_window{256};
}  // namespace

struct ShardArena::Impl {
  Impl(int threads, bool adaptive, int64_t period, int64_t window)
      : arena(threads),
        governor(threads, period, window),
        adaptive(adaptive),
        claimed(std::make_unique<std::atomic<bool>[]>(threads)) {}
  tbb::task_arena arena;
  ThreadGovernor governor;
  bool adaptive;
  std::unique_ptr<std::atomic<bool>[]> claimed;  // ForEachSlot's, one per slot
};

ShardArena::ShardArena(int threads)
    : ShardArena(threads, g_adaptive_default.load(), g_period.load(), g_window.load()) {}
ShardArena::ShardArena(int threads, bool adaptive, int64_t period, int64_t window)
    : impl_(std::make_unique<Impl>(std::max(1, threads), adaptive, period, window)) {}
ShardArena::~ShardArena() = default;

void ShardArena::SetAdaptiveDefault(bool adaptive, int64_t period, int64_t window) {
  g_adaptive_default.store(adaptive);
  g_period.store(period);
  g_window.store(window);
}

int ShardArena::threads() const { return impl_->arena.max_concurrency(); }

int ShardArena::active_threads() const {
  return impl_->adaptive ? impl_->governor.Next() : threads();
}

int64_t ShardArena::thread_switches() const { return impl_->governor.switches(); }

namespace {
// Times `run` for the governor when the arena is adaptive.
template <typename Run>
void Governed(bool adaptive, ThreadGovernor& governor, Run&& run) {
  if (!adaptive) {
    run(0);
    return;
  }
  const int threads = governor.Next();
  const auto start = std::chrono::steady_clock::now();
  run(threads);
  governor.Record(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}
}  // namespace

void ShardArena::Parallel(int count, const std::function<void(int)>& fn) {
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

void ShardArena::ForEach(int count, const std::function<void(int)>& fn) {
  Governed(impl_->adaptive, impl_->governor, [&](int threads) {
    if (threads == 1) {
      for (int i = 0; i < count; ++i) fn(i);
      return;
    }
    Parallel(count, fn);
  });
}

int ShardArena::Slot() const {
  const int slot = tbb::this_task_arena::current_thread_index();
  return slot >= 0 && slot < threads() ? slot : 0;
}

int ShardArena::ForEachSlot(int count, const std::function<void(int)>& fn, bool first_alone) {
  const int n = std::clamp(count, 1, threads());
  if (n == 1) {
    fn(0);
    return 1;
  }
  int ran = n;
  Governed(impl_->adaptive, impl_->governor, [&](int threads) {
    if (threads == 1) {
      ran = first_alone ? 1 : n;
      for (int slot = 0; slot < ran; ++slot) fn(slot);
      return;
    }
    // A task runs on whichever thread takes it: it claims the thread's own slot, or the first
    // unclaimed one when two tasks land on one thread, so that every slot runs exactly once.
    std::atomic<bool>* claimed = impl_->claimed.get();
    for (int i = 0; i < n; ++i) claimed[i].store(false, std::memory_order_relaxed);
    Parallel(n, [&](int) {
      int slot = Slot();
      if (slot >= n || claimed[slot].exchange(true)) {
        slot = 0;
        while (claimed[slot].exchange(true)) ++slot;
      }
      fn(slot);
    });
  });
  return ran;
}

void ShardArena::Ranges(int64_t n, const std::function<void(int64_t, int64_t)>& fn) {
  constexpr int64_t kGrain = 32768;  // elements per range: well above a task's overhead
  if (threads() == 1 || n <= kGrain) {
    fn(0, n);
    return;
  }
  Governed(impl_->adaptive, impl_->governor, [&](int threads) {
    if (threads == 1) {
      fn(0, n);  // the ranges' results do not depend on the split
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
  });
}

kernels::Adam::RangeRunner ShardArena::Runner() {
  return [this](int64_t n, const std::function<void(int64_t, int64_t)>& fn) { Ranges(n, fn); };
}

}  // namespace bsac::algo
