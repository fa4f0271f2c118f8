// Replay buffer: a ring of transitions from E environments, added one batch of E per env step.
//
// Memory: observations are stored once. The next observation of slot s is the observation of
// slot s + E (the same env one step later), except at an episode's end, where the true final
// observation is kept in a small side ring (capacity / 16 + E rows, by default), and for the
// newest E slots, whose next observations wait in a per-env row. So memory is about
// 1.07 x the observation bytes plus the actions, not 2x.
//
// Sampling is uniform with replacement over the slots that hold a complete transition, seeded
// by (seed, stream = sample call), and wraps around the ring correctly.
#pragma once

#include <cstdint>
#include <vector>

namespace bsac::algo {

struct ReplayBatch {
  int batch = 0;
  std::vector<float> obs;         // [B x O] batch-major
  std::vector<float> next_obs;    // [B x O] batch-major
  std::vector<float> action;      // [A x B] feature-major (as the critics read it)
  std::vector<float> reward;      // [B]
  std::vector<float> terminated;  // [B], 1 or 0
};

class ReplayBuffer {
 public:
  ReplayBuffer() = default;
  // capacity in transitions, rounded up to a multiple of num_envs.
  ReplayBuffer(int64_t capacity, int obs_size, int action_size, int num_envs,
               int64_t final_capacity = -1);

  // Adds one transition per env: obs[E x O] (before the step), action[E x A], reward[E],
  // terminated[E], truncated[E], next_obs[E x O] (what the step returned before any autoreset:
  // the true final observation where an episode ended).
  void Add(const float* obs, const float* action, const double* reward, const uint8_t* terminated,
           const uint8_t* truncated, const float* next_obs);

  // Fills `out` with `batch` uniformly drawn transitions.
  void Sample(int batch, uint64_t seed, uint64_t stream, ReplayBatch& out) const;

  int64_t size() const { return size_; }          // transitions stored
  int64_t capacity() const { return capacity_; }
  int64_t added() const { return added_; }         // transitions ever added
  int obs_size() const { return obs_size_; }
  int action_size() const { return action_size_; }
  int num_envs() const { return num_envs_; }
  // Bytes held by the buffer's arrays.
  int64_t MemoryBytes() const;
  // Slots whose final observation was recycled before the slot itself; never sampled.
  int64_t lost_final_observations() const;

  // Direct access, for dumps: slot s of the ring (0 <= s < capacity).
  const float* obs_at(int64_t slot) const { return obs_.data() + slot * obs_size_; }
  const float* action_at(int64_t slot) const { return action_.data() + slot * action_size_; }
  float reward_at(int64_t slot) const { return reward_[slot]; }
  bool terminated_at(int64_t slot) const { return flags_[slot] & kTerminated; }
  bool truncated_at(int64_t slot) const { return flags_[slot] & kTruncated; }
  // The next observation of a slot holding a complete transition.
  const float* next_obs_at(int64_t slot) const;
  bool complete(int64_t slot) const;

  // The whole internal state, for dumps that restore the buffer exactly (engine/checkpoint.h).
  // Arrays: obs [capacity x O], action [capacity x A], reward [capacity], flags [capacity]
  // (bit 0 terminated, bit 1 truncated), final_index [capacity] (-1, or the ever-added count of
  // the slot's final-observation row), final_obs [final_capacity x O], final_owner
  // [final_capacity] (-1, or the slot the row belongs to), head_next [E x O].
  template <typename F, typename I, typename U>
  struct StorageOf {
    F* obs;
    F* action;
    F* reward;
    U* flags;
    I* final_index;
    F* final_obs;
    I* final_owner;
    F* head_next;
  };
  using Storage = StorageOf<float, int64_t, uint8_t>;
  using ConstStorage = StorageOf<const float, const int64_t, const uint8_t>;
  static constexpr uint8_t kTerminatedFlag = 1, kTruncatedFlag = 2;
  ConstStorage storage() const;
  // For restoring in place, block by block; call Restore() afterwards.
  Storage mutable_storage();
  int64_t final_capacity() const { return final_capacity_; }
  int64_t final_added() const { return final_added_; }    // final observations ever stored
  // Sets the counters after the arrays were written through mutable_storage() and checks that
  // arrays and counters agree; otherwise throws std::invalid_argument naming the first
  // inconsistency and leaves the buffer empty.
  void Restore(int64_t added, int64_t final_added);

 private:
  static constexpr uint8_t kTerminated = kTerminatedFlag, kTruncated = kTruncatedFlag;
  int obs_size_ = 0, action_size_ = 0, num_envs_ = 1;
  int64_t capacity_ = 0, final_capacity_ = 0;
  int64_t size_ = 0, added_ = 0, final_added_ = 0;
  std::vector<float> obs_, action_, reward_;
  std::vector<uint8_t> flags_;
  std::vector<int64_t> final_index_;  // per slot: row in final_obs_ (ever-added count), or -1
  std::vector<float> final_obs_;
  std::vector<int64_t> final_owner_;  // per final row: the slot it belongs to
  std::vector<float> head_next_;      // [E x O]: next obs of each env's newest slot
};

}  // namespace bsac::algo
