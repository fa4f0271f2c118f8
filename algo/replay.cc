#include "algo/replay.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "kernels/rng.h"

namespace bsac::algo {

ReplayBuffer::ReplayBuffer(int64_t capacity, int obs_size, int action_size, int num_envs,
                           int64_t final_capacity)
    : obs_size_(obs_size), action_size_(action_size), num_envs_(num_envs) {
  if (capacity <= 0 || obs_size <= 0 || action_size <= 0 || num_envs <= 0) {
    throw std::invalid_argument("replay buffer: capacity, sizes and env count must be positive");
  }
  capacity_ = (capacity + num_envs - 1) / num_envs * num_envs;
  final_capacity_ = final_capacity > 0 ? final_capacity : capacity_ / 16 + num_envs;
  obs_.assign(static_cast<size_t>(capacity_ * obs_size), 0.0f);
  action_.assign(static_cast<size_t>(capacity_ * action_size), 0.0f);
  reward_.assign(static_cast<size_t>(capacity_), 0.0f);
  flags_.assign(static_cast<size_t>(capacity_), 0);
  final_index_.assign(static_cast<size_t>(capacity_), -1);
  final_obs_.assign(static_cast<size_t>(final_capacity_ * obs_size), 0.0f);
  final_owner_.assign(static_cast<size_t>(final_capacity_), -1);
  head_next_.assign(static_cast<size_t>(num_envs) * obs_size, 0.0f);
}

void ReplayBuffer::Add(const float* obs, const float* action, const double* reward,
                       const uint8_t* terminated, const uint8_t* truncated,
                       const float* next_obs) {
  const int64_t base = added_ % capacity_;
  for (int e = 0; e < num_envs_; ++e) {
    const int64_t slot = base + e;
    std::copy_n(obs + int64_t{e} * obs_size_, obs_size_, obs_.data() + slot * obs_size_);
    std::copy_n(action + int64_t{e} * action_size_, action_size_,
                action_.data() + slot * action_size_);
    reward_[slot] = static_cast<float>(reward[e]);
    flags_[slot] = (terminated[e] ? kTerminated : 0) | (truncated[e] ? kTruncated : 0);
    const float* next = next_obs + int64_t{e} * obs_size_;
    if (terminated[e] || truncated[e]) {
      const int64_t row = final_added_ % final_capacity_;
      std::copy_n(next, obs_size_, final_obs_.data() + row * obs_size_);
      final_owner_[row] = slot;
      final_index_[slot] = final_added_++;
    } else {
      final_index_[slot] = -1;
      std::copy_n(next, obs_size_, head_next_.data() + int64_t{e} * obs_size_);
    }
  }
  added_ += num_envs_;
  size_ = std::min(added_, capacity_);
}

bool ReplayBuffer::complete(int64_t slot) const {
  if (slot < 0 || slot >= size_) return false;
  const int64_t k = final_index_[slot];
  if (k < 0) return true;  // next obs is in the ring or the head row
  // The final row must not have been recycled for a newer episode end.
  return final_added_ - k <= final_capacity_ && final_owner_[k % final_capacity_] == slot;
}

const float* ReplayBuffer::next_obs_at(int64_t slot) const {
  const int64_t k = final_index_[slot];
  if (k >= 0) return final_obs_.data() + (k % final_capacity_) * obs_size_;
  // The newest E slots [added - E, added) have no successor in the ring yet.
  const int64_t newest_base = (added_ - num_envs_) % capacity_;
  if (slot >= newest_base && slot < newest_base + num_envs_) {
    return head_next_.data() + (slot - newest_base) * obs_size_;
  }
  return obs_.data() + ((slot + num_envs_) % capacity_) * obs_size_;
}

int64_t ReplayBuffer::lost_final_observations() const {
  int64_t lost = 0;
  for (int64_t s = 0; s < size_; ++s) lost += !complete(s);
  return lost;
}

void ReplayBuffer::Sample(int batch, uint64_t seed, uint64_t stream, ReplayBatch& out) const {
  if (size_ == 0) throw std::logic_error("replay buffer: sampling from an empty buffer");
  out.batch = batch;
  out.obs.resize(static_cast<size_t>(batch) * obs_size_);
  out.next_obs.resize(out.obs.size());
  out.action.resize(static_cast<size_t>(action_size_) * batch);
  out.reward.resize(batch);
  out.terminated.resize(batch);
  kernels::RandomStream rng(seed, stream);
  for (int b = 0; b < batch; ++b) {
    int64_t slot;
    do {
      slot = std::min<int64_t>(static_cast<int64_t>(rng.Uniform() * size_), size_ - 1);
    } while (!complete(slot));
    std::copy_n(obs_at(slot), obs_size_, out.obs.data() + int64_t{b} * obs_size_);
    std::copy_n(next_obs_at(slot), obs_size_, out.next_obs.data() + int64_t{b} * obs_size_);
    for (int a = 0; a < action_size_; ++a) out.action[a * batch + b] = action_at(slot)[a];
    out.reward[b] = reward_[slot];
    out.terminated[b] = terminated_at(slot) ? 1.0f : 0.0f;
  }
}

ReplayBuffer::ConstStorage ReplayBuffer::storage() const {
  return {obs_.data(),        action_.data(),    reward_.data(),      flags_.data(),
          final_index_.data(), final_obs_.data(), final_owner_.data(), head_next_.data()};
}

ReplayBuffer::Storage ReplayBuffer::mutable_storage() {
  return {obs_.data(),        action_.data(),    reward_.data(),      flags_.data(),
          final_index_.data(), final_obs_.data(), final_owner_.data(), head_next_.data()};
}

void ReplayBuffer::Restore(int64_t added, int64_t final_added) {
  added_ = size_ = final_added_ = 0;  // empty unless every check passes
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("replay buffer restore: " + what);
  };
  if (added < 0 || added % num_envs_ != 0) {
    fail("added count " + std::to_string(added) + " is not a non-negative multiple of " +
         std::to_string(num_envs_) + " envs");
  }
  if (final_added < 0) fail("negative final-observation count " + std::to_string(final_added));
  const int64_t size = std::min(added, capacity_);
  for (int64_t s = 0; s < capacity_; ++s) {
    const uint8_t f = flags_[s];
    const int64_t k = final_index_[s];
    const std::string at = " at slot " + std::to_string(s);
    if (f > (kTerminated | kTruncated)) fail("flags " + std::to_string(f) + at);
    if (s >= size && (f != 0 || k != -1)) fail("data beyond the stored size" + at);
    if ((f != 0) != (k >= 0)) fail("episode end and final-observation row disagree" + at);
    if (k < -1 || k >= final_added) {
      fail("final-observation row " + std::to_string(k) + " out of range" + at);
    }
  }
  for (int64_t r = 0; r < final_capacity_; ++r) {
    if (final_owner_[r] < -1 || final_owner_[r] >= capacity_) {
      fail("final-observation row " + std::to_string(r) + " owned by slot " +
           std::to_string(final_owner_[r]) + ", outside the ring");
    }
  }
  added_ = added;
  size_ = size;
  final_added_ = final_added;
}

int64_t ReplayBuffer::MemoryBytes() const {
  return static_cast<int64_t>((obs_.size() + action_.size() + reward_.size() + final_obs_.size() +
                               head_next_.size()) * sizeof(float) +
                              flags_.size() + (final_index_.size() + final_owner_.size()) * 8);
}

}  // namespace bsac::algo
