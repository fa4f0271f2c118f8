// The vectorised pool: actions[E x A] -> validate all -> T threads step E envs (one mjData each,
// one shared mjModel) -> autoreset -> preallocated output rows (obs, final_obs, reward, flags).
//
// Sync:  Reset(); loop { Step(actions); read obs(), reward(), ... }
// Async (EnvPool's model, batch_size B <= num_envs E):
//        Reset(); Send(all E actions, ids 0..E-1); loop { b = Recv(); Send(actions for b's
//        envs, b.env_ids) } -- Recv returns the first B envs to finish, in finishing order.
//
// Autoreset happens in the step that ends an episode (terminated or truncated):
//   final_obs[i] = the observation the action led to (every step, ended or not);
//   obs[i]       = the reset observation of the next episode if it ended, else = final_obs[i];
//   reward, terminated, truncated = of the step just taken (both flags may be set);
//   episode_return[i], episode_length[i] = totals of env i's episode including this step, i.e.
//   of the finished episode when a flag is set.
// A step in which MuJoCo found a diverging simulation (mjWARN_BADQPOS/BADQVEL/BADQACC; MuJoCo
// then resets that mjData by itself) ends the episode as terminated with reward 0, final_obs =
// the last valid observation, and adds 1 to divergence_count().
//
// Seeding: env i of a pool seeded s draws its reset noise from Rng::ForStream(s, i), so the
// results are bit-identical for any thread count, scheduling, and sync or async stepping.
// All output arrays are allocated once; Step and Recv do not allocate, Send only oneTBB's task
// objects (from its pooled allocator). Bad input throws
// std::invalid_argument and changes nothing; a MuJoCo error inside a step (std::runtime_error)
// leaves that env's state unspecified.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "vecenv/env.h"

namespace bsac::vecenv {

struct PoolOptions {
  std::string task;      // a name from TaskNames()
  int num_envs = 1;      // E
  int num_threads = 1;   // T, threads of the pool's oneTBB arena (the caller counts as one)
  int batch_size = 0;    // B, envs per Recv; 0 means num_envs
  std::uint64_t seed = 0;
};

// Rows of step results. For the sync outputs, row i is env i; for Recv, row r is env env_ids[r].
// Float rows have spec().obs_size entries each.
struct Batch {
  int size = 0;
  std::span<const int> env_ids;               // [size]
  std::span<const float> obs;                 // [size x O]
  std::span<const float> final_obs;           // [size x O]
  std::span<const double> reward;             // [size]
  std::span<const std::uint8_t> terminated;   // [size], 0 or 1
  std::span<const std::uint8_t> truncated;    // [size], 0 or 1
  std::span<const double> episode_return;     // [size]
  std::span<const std::int32_t> episode_length;  // [size]
};

class Pool {
 public:
  // Throws std::invalid_argument for an unknown task or sizes out of range, std::runtime_error
  // when the model file cannot be loaded.
  explicit Pool(const PoolOptions& options);
  ~Pool();  // waits for steps still in flight
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  const TaskSpec& spec() const { return spec_; }
  int num_envs() const { return num_envs_; }
  int num_threads() const { return num_threads_; }
  int batch_size() const { return batch_size_; }

  // Starts a new episode in every env: obs = reset observations, flags and rewards zero.
  void Reset();
  // Steps every env. actions: [E x A] float32. Throws std::invalid_argument (sizes in the
  // message) for a wrong size, or naming the env for a NaN/inf action; then no env is stepped.
  void Step(std::span<const float> actions);

  // Queues one step for each env in env_ids (actions [n x A], row r for env_ids[r]); returns at
  // once. The ids must be in range, distinct, and not already sent without a Recv since.
  // Validated as a whole before anything is queued, as in Step.
  void Send(std::span<const float> actions, std::span<const int> env_ids);
  // Blocks until B sent envs have finished and returns them. The views stay valid until the
  // next Send or Recv. Throws std::logic_error when fewer than B steps are pending.
  Batch Recv();

  // The sync outputs (row i = env i), mapped without copying; the addresses never change.
  // While async steps are in flight they are being written; read Recv's batches instead.
  Batch outputs() const;
  std::span<const float> obs() const { return sync_.obs; }              // [E x O]
  std::span<const float> final_obs() const { return sync_.final_obs; }  // [E x O]
  std::span<const double> reward() const { return sync_.reward; }       // [E]
  std::span<const std::uint8_t> terminated() const { return sync_.terminated; }  // [E]
  std::span<const std::uint8_t> truncated() const { return sync_.truncated; }    // [E]
  std::span<const double> episode_return() const { return sync_.episode_return; }
  std::span<const std::int32_t> episode_length() const { return sync_.episode_length; }

  // Steps that MuJoCo's divergence checks ended (see the header comment), over the pool's life.
  std::uint64_t divergence_count() const;

  // Env i, e.g. for its state (GetState/SetState) or its random stream (rng().State()).
  // Throws std::invalid_argument when i is out of range. Not while steps are in flight.
  Env& env(int i);

 private:
  struct Rows {
    explicit Rows(int rows = 0, int obs_size = 0);
    Batch View(int first, int count, int obs_size) const;
    std::vector<int> env_ids;
    std::vector<float> obs, final_obs;
    std::vector<double> reward;
    std::vector<std::uint8_t> terminated, truncated;
    std::vector<double> episode_return;
    std::vector<std::int32_t> episode_length;
  };
  struct Async;    // pool.cc: the async arena, its counters and lock
  struct Threads;  // pool.cc: the sync arena

  void CheckEnvId(int i, const char* where) const;
  void CheckFinite(std::span<const float> actions, std::span<const int> env_ids,
                   const char* where) const;
  void CheckIdle(const char* where) const;
  // Steps env i with action[A] into row i of sync_ and autoresets.
  void StepEnv(int i, const float* action);
  void AsyncStep(int i);  // runs on an arena thread

  TaskSpec spec_;
  int num_envs_ = 0;
  int num_threads_ = 0;
  int batch_size_ = 0;
  int grain_ = 1;
  bool reset_done_ = false;
  std::shared_ptr<const mjModel> model_;
  std::vector<std::unique_ptr<Env>> envs_;
  Rows sync_;
  Rows batches_;                 // async: num_batches_ x B rows
  int num_batches_ = 0;
  std::vector<float> actions_;   // async: [E x A], copied at Send
  std::vector<std::uint8_t> sent_;  // caller side: env sent and not yet received
  std::int64_t outstanding_ = 0;    // caller side: sent and not yet received
  std::int64_t received_batches_ = 0;
  std::unique_ptr<Threads> threads_;
  std::unique_ptr<Async> async_;
};

}  // namespace bsac::vecenv
