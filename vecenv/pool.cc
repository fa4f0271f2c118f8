#include "vecenv/pool.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <mutex>
#include <stdexcept>

#include "common/tsan.h"
#include "vecenv/registry.h"

namespace bsac::vecenv {

struct Pool::Threads {
  explicit Threads(int num_threads) : arena(num_threads) {}
  tbb::task_arena arena;  // T slots, one reserved for the calling thread
  std::atomic<std::uint64_t> divergences{0};
};

struct Pool::Async {
  Async(int num_threads, int num_batches)
      // Enqueued tasks run on workers only, so no slot is reserved for the caller, and the
      // process-wide worker limit (hardware threads - 1 by default) is raised to T while the
      // pool lives; a stricter limit set by the application still wins.
      : control(tbb::global_control::max_allowed_parallelism,
                std::max<std::size_t>(
                    tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism),
                    static_cast<std::size_t>(num_threads) + 1)),
        arena(num_threads, 0),
        ready(num_batches, 0) {}
  tbb::global_control control;
  tbb::task_arena arena;
  std::atomic<std::int64_t> next_slot{0};  // finishing order of the async steps
  std::mutex mutex;                        // guards ready, in_flight, error
  std::condition_variable cv;
  std::vector<int> ready;                  // [num_batches] rows written per batch
  std::int64_t in_flight = 0;
  std::exception_ptr error;
  ForkJoin edges;                          // Send -> AsyncStep (results return under mutex)
};

Pool::Rows::Rows(int rows, int obs_size)
    : env_ids(rows, 0),
      obs(static_cast<std::size_t>(rows) * obs_size, 0.0f),
      final_obs(static_cast<std::size_t>(rows) * obs_size, 0.0f),
      reward(rows, 0.0),
      terminated(rows, 0),
      truncated(rows, 0),
      episode_return(rows, 0.0),
      episode_length(rows, 0) {}

Batch Pool::Rows::View(int first, int count, int obs_size) const {
  const std::size_t o = static_cast<std::size_t>(obs_size);
  Batch b;
  b.size = count;
  b.env_ids = std::span<const int>(env_ids).subspan(first, count);
  b.obs = std::span<const float>(obs).subspan(first * o, count * o);
  b.final_obs = std::span<const float>(final_obs).subspan(first * o, count * o);
  b.reward = std::span<const double>(reward).subspan(first, count);
  b.terminated = std::span<const std::uint8_t>(terminated).subspan(first, count);
  b.truncated = std::span<const std::uint8_t>(truncated).subspan(first, count);
  b.episode_return = std::span<const double>(episode_return).subspan(first, count);
  b.episode_length = std::span<const std::int32_t>(episode_length).subspan(first, count);
  return b;
}

Pool::Pool(const PoolOptions& options)
    : num_envs_(options.num_envs),
      num_threads_(options.num_threads),
      batch_size_(options.batch_size == 0 ? options.num_envs : options.batch_size) {
  const TaskEntry task = FindTask(options.task);
  if (num_envs_ < 1 || num_threads_ < 1 || batch_size_ < 1 || batch_size_ > num_envs_) {
    throw std::invalid_argument(
        "Pool: need num_envs >= 1, num_threads >= 1 and 1 <= batch_size <= num_envs; got "
        "num_envs " + std::to_string(num_envs_) + ", num_threads " +
        std::to_string(num_threads_) + ", batch_size " + std::to_string(options.batch_size));
  }
  model_ = LoadTaskModel(task.name);
  envs_.reserve(num_envs_);
  for (int i = 0; i < num_envs_; ++i) {
    envs_.push_back(task.make(model_, Rng::ForStream(options.seed, i)));
  }
  spec_ = envs_[0]->spec();
  const int o = spec_.obs_size;
  sync_ = Rows(num_envs_, o);
  for (int i = 0; i < num_envs_; ++i) sync_.env_ids[i] = i;
  num_batches_ = (num_envs_ + batch_size_ - 1) / batch_size_ + 1;
  batches_ = Rows(num_batches_ * batch_size_, o);
  actions_.assign(static_cast<std::size_t>(num_envs_) * spec_.action_size, 0.0f);
  sent_.assign(num_envs_, 0);
  grain_ = std::max(1, num_envs_ / (4 * num_threads_));
  threads_ = std::make_unique<Threads>(num_threads_);
}

Pool::~Pool() {
  if (async_ != nullptr) {
    std::unique_lock<std::mutex> lock(async_->mutex);
    async_->cv.wait(lock, [this] { return async_->in_flight == 0; });
  }
}

void Pool::CheckEnvId(int i, const char* where) const {
  if (i < 0 || i >= num_envs_) {
    throw std::invalid_argument(std::string(where) + ": env id " + std::to_string(i) +
                                " out of range [0, " + std::to_string(num_envs_) + ")");
  }
}

void Pool::CheckFinite(std::span<const float> actions, std::span<const int> env_ids,
                       const char* where) const {
  const std::size_t a = spec_.action_size;
  for (std::size_t k = 0; k < actions.size(); ++k) {
    if (!std::isfinite(actions[k])) {
      const std::size_t row = k / a;
      const int env = env_ids.empty() ? static_cast<int>(row) : env_ids[row];
      throw std::invalid_argument(std::string(where) + ": action of env " + std::to_string(env) +
                                  " is not finite (component " + std::to_string(k % a) + " = " +
                                  std::to_string(actions[k]) + "); no env was stepped");
    }
  }
}

void Pool::CheckIdle(const char* where) const {
  if (outstanding_ > 0) {
    throw std::logic_error(std::string(where) + ": " + std::to_string(outstanding_) +
                           " async steps are pending; Recv them first");
  }
}

void Pool::Reset() {
  CheckIdle("Pool::Reset");
  const std::size_t o = spec_.obs_size;
  auto reset = [&](int i) {
    envs_[i]->Reset(&sync_.obs[i * o]);
    std::copy_n(&sync_.obs[i * o], o, &sync_.final_obs[i * o]);
    sync_.reward[i] = 0;
    sync_.terminated[i] = 0;
    sync_.truncated[i] = 0;
    sync_.episode_return[i] = 0;
    sync_.episode_length[i] = 0;
  };
  ForkJoin edges;
  edges.Spawning();
  threads_->arena.execute([&] {
    // The range form: oneTBB copies the body into its task, which a worker may read before the
    // body's first statement (the index form reads it from this thread's stack).
    tbb::parallel_for(
        tbb::blocked_range<int>(0, num_envs_),
        [&](const tbb::blocked_range<int>& r) {
          edges.TaskBegins();
          for (int i = r.begin(); i < r.end(); ++i) reset(i);
          edges.TaskEnds();
        });
  });
  edges.Joined();
  reset_done_ = true;
}

void Pool::StepEnv(int i, const float* action) {
  const std::size_t o = spec_.obs_size;
  Env& env = *envs_[i];
  float* final_obs = &sync_.final_obs[i * o];
  float* obs = &sync_.obs[i * o];
  const StepResult r = env.Step(action, final_obs);
  sync_.reward[i] = r.reward;
  sync_.terminated[i] = r.terminated;
  sync_.truncated[i] = r.truncated;
  sync_.episode_return[i] = env.episode_return();
  sync_.episode_length[i] = env.episode_step();
  if (r.diverged) threads_->divergences.fetch_add(1, std::memory_order_relaxed);
  if (r.terminated || r.truncated) {
    env.Reset(obs);
  } else {
    std::memcpy(obs, final_obs, o * sizeof(float));
  }
}

void Pool::Step(std::span<const float> actions) {
  const std::size_t a = spec_.action_size;
  if (actions.size() != num_envs_ * a) {
    throw std::invalid_argument("Pool::Step: actions has " + std::to_string(actions.size()) +
                                " floats, expected num_envs x action_size = " +
                                std::to_string(num_envs_) + " x " + std::to_string(a) + " = " +
                                std::to_string(num_envs_ * a));
  }
  CheckFinite(actions, {}, "Pool::Step");
  CheckIdle("Pool::Step");
  if (!reset_done_) throw std::logic_error("Pool::Step: call Reset() before the first step");
  const float* act = actions.data();
  if (num_threads_ == 1 || num_envs_ == 1) {
    for (int i = 0; i < num_envs_; ++i) StepEnv(i, act + i * a);
    return;
  }
  ForkJoin edges;
  edges.Spawning();
  threads_->arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, num_envs_, grain_),
        [&](const tbb::blocked_range<int>& r) {
          edges.TaskBegins();
          for (int i = r.begin(); i < r.end(); ++i) StepEnv(i, act + i * a);
          edges.TaskEnds();
        },
        tbb::simple_partitioner());
  });
  edges.Joined();
}

void Pool::Send(std::span<const float> actions, std::span<const int> env_ids) {
  const std::size_t a = spec_.action_size;
  const std::size_t n = env_ids.size();
  if (actions.size() != n * a) {
    throw std::invalid_argument("Pool::Send: actions has " + std::to_string(actions.size()) +
                                " floats for " + std::to_string(n) +
                                " env ids, expected env_ids x action_size = " + std::to_string(n) +
                                " x " + std::to_string(a) + " = " + std::to_string(n * a));
  }
  if (!reset_done_) throw std::logic_error("Pool::Send: call Reset() before the first step");
  for (std::size_t r = 0; r < n; ++r) {
    CheckEnvId(env_ids[r], "Pool::Send");
    if (sent_[env_ids[r]] != 0) {
      // Either sent earlier and not received yet, or twice in this call: undo this call's marks.
      for (std::size_t q = 0; q < r; ++q) sent_[env_ids[q]] = 0;
      throw std::invalid_argument("Pool::Send: env " + std::to_string(env_ids[r]) +
                                  " appears twice or already has a step pending (Recv it first)");
    }
    sent_[env_ids[r]] = 1;
  }
  try {
    CheckFinite(actions, env_ids, "Pool::Send");
  } catch (...) {
    for (std::size_t r = 0; r < n; ++r) sent_[env_ids[r]] = 0;
    throw;
  }
  if (n == 0) return;
  if (async_ == nullptr) async_ = std::make_unique<Async>(num_threads_, num_batches_);
  for (std::size_t r = 0; r < n; ++r) {
    std::copy_n(&actions[r * a], a, &actions_[env_ids[r] * a]);
  }
  {
    std::lock_guard<std::mutex> lock(async_->mutex);
    async_->in_flight += static_cast<std::int64_t>(n);
  }
  outstanding_ += static_cast<std::int64_t>(n);
  Async* async = async_.get();
  async->edges.Fork();
  async->edges.Spawning();
  for (std::size_t r = 0; r < n; ++r) {
    const int i = env_ids[r];
    // The task reads only its captures before TaskBegins orders it after this thread.
    async->arena.enqueue([this, async, i] {
      async->edges.TaskBegins();
      AsyncStep(i);
    });
  }
  async->edges.Spawned();
}

void Pool::AsyncStep(int i) {
  try {
    StepEnv(i, &actions_[i * spec_.action_size]);
  } catch (...) {
    std::lock_guard<std::mutex> lock(async_->mutex);
    if (async_->error == nullptr) async_->error = std::current_exception();
  }
  // Claim the next row in finishing order and copy env i's results there.
  // acq_rel: the claim of a row that an earlier batch used comes after claims by steps sent
  // after the caller read that batch; the counter carries that order (a release sequence).
  const std::int64_t slot = async_->next_slot.fetch_add(1, std::memory_order_acq_rel);
  const int batch = static_cast<int>((slot / batch_size_) % num_batches_);
  const std::size_t row = static_cast<std::size_t>(batch) * batch_size_ + slot % batch_size_;
  const std::size_t o = spec_.obs_size;
  batches_.env_ids[row] = i;
  std::copy_n(&sync_.obs[i * o], o, &batches_.obs[row * o]);
  std::copy_n(&sync_.final_obs[i * o], o, &batches_.final_obs[row * o]);
  batches_.reward[row] = sync_.reward[i];
  batches_.terminated[row] = sync_.terminated[i];
  batches_.truncated[row] = sync_.truncated[i];
  batches_.episode_return[row] = sync_.episode_return[i];
  batches_.episode_length[row] = sync_.episode_length[i];
  std::lock_guard<std::mutex> lock(async_->mutex);
  --async_->in_flight;
  if (++async_->ready[batch] == batch_size_ || async_->in_flight == 0) async_->cv.notify_all();
}

Batch Pool::Recv() {
  if (outstanding_ < batch_size_) {
    throw std::logic_error("Pool::Recv: " + std::to_string(outstanding_) +
                           " steps pending, fewer than batch_size " + std::to_string(batch_size_) +
                           "; Send more first");
  }
  const int batch = static_cast<int>(received_batches_ % num_batches_);
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(async_->mutex);
    async_->cv.wait(lock, [&] { return async_->ready[batch] == batch_size_; });
    async_->ready[batch] = 0;
    std::swap(error, async_->error);
  }
  ++received_batches_;
  outstanding_ -= batch_size_;
  const Batch b = batches_.View(batch * batch_size_, batch_size_, spec_.obs_size);
  for (int id : b.env_ids) sent_[id] = 0;
  if (error != nullptr) std::rethrow_exception(error);  // a MuJoCo error inside a step
  return b;
}

Batch Pool::outputs() const { return sync_.View(0, num_envs_, spec_.obs_size); }

std::uint64_t Pool::divergence_count() const {
  return threads_->divergences.load(std::memory_order_relaxed);
}

Env& Pool::env(int i) {
  CheckEnvId(i, "Pool::env");
  return *envs_[i];
}

}  // namespace bsac::vecenv
