#include "algo/replay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

namespace bsac::algo {
namespace {

// A naive model of the stream: every transition with its full next observation, by add order.
struct Naive {
  std::vector<std::vector<float>> obs, next;
  std::vector<float> reward;
  std::vector<uint8_t> term;
};

// Runs E envs with random episode ends for `steps` env steps; observation values encode
// (env, step) so that any mix-up shows.
Naive Fill(ReplayBuffer& rb, int steps, int obs_size, int seed) {
  const int e_count = rb.num_envs(), a = rb.action_size();
  Naive naive;
  std::vector<float> cur(size_t(e_count) * obs_size);
  for (int e = 0; e < e_count; ++e) {
    for (int j = 0; j < obs_size; ++j) cur[e * obs_size + j] = 1000.0f * e + j;
  }
  uint32_t x = 12345u + seed;
  auto rnd = [&] { return (x = x * 1664525u + 1013904223u) >> 8; };
  for (int t = 0; t < steps; ++t) {
    std::vector<float> action(size_t(e_count) * a), next(cur.size()), after(cur.size());
    std::vector<double> reward(e_count);
    std::vector<uint8_t> term(e_count), trunc(e_count);
    for (int e = 0; e < e_count; ++e) {
      for (int j = 0; j < a; ++j) action[e * a + j] = 0.01f * t + j;
      reward[e] = t + 0.5 * e;
      term[e] = rnd() % 7 == 0;
      trunc[e] = !term[e] && rnd() % 11 == 0;
      for (int j = 0; j < obs_size; ++j) {
        next[e * obs_size + j] = 1000.0f * e + 100000.0f * (t + 1) + j;
        // After an episode end the env resets: the next obs in the ring differs from the final.
        after[e * obs_size + j] = (term[e] || trunc[e]) ? -next[e * obs_size + j] : next[e * obs_size + j];
      }
    }
    rb.Add(cur.data(), action.data(), reward.data(), term.data(), trunc.data(), next.data());
    for (int e = 0; e < e_count; ++e) {
      naive.obs.emplace_back(cur.begin() + e * obs_size, cur.begin() + (e + 1) * obs_size);
      naive.next.emplace_back(next.begin() + e * obs_size, next.begin() + (e + 1) * obs_size);
      naive.reward.push_back(static_cast<float>(reward[e]));
      naive.term.push_back(term[e]);
    }
    cur = after;
  }
  return naive;
}

TEST(ReplayBuffer, NextObservationsMatchTheStreamAcrossTheWrap) {
  const int obs_size = 3, envs = 4;
  ReplayBuffer rb(40, obs_size, 2, envs, /*final_capacity=*/64);
  const Naive naive = Fill(rb, 37, obs_size, 0);  // 148 transitions into 40 slots
  ASSERT_EQ(rb.size(), 40);
  const int64_t added = rb.added();
  for (int64_t k = added - rb.size(); k < added; ++k) {
    const int64_t slot = k % rb.capacity();
    ASSERT_TRUE(rb.complete(slot));
    for (int j = 0; j < obs_size; ++j) {
      ASSERT_EQ(rb.obs_at(slot)[j], naive.obs[k][j]) << k;
      ASSERT_EQ(rb.next_obs_at(slot)[j], naive.next[k][j]) << "transition " << k << " slot " << slot;
    }
    ASSERT_EQ(rb.reward_at(slot), naive.reward[k]);
    ASSERT_EQ(rb.terminated_at(slot), naive.term[k] != 0);
  }
}

TEST(ReplayBuffer, SamplesUniformlyAndReproducibly) {
  const int obs_size = 2;
  ReplayBuffer rb(64, obs_size, 1, 2);
  Fill(rb, 50, obs_size, 1);
  ReplayBatch a, b, c;
  rb.Sample(256, 9, 3, a);
  rb.Sample(256, 9, 3, b);
  rb.Sample(256, 9, 4, c);
  EXPECT_EQ(a.obs, b.obs);
  EXPECT_EQ(a.action, b.action);
  EXPECT_NE(a.obs, c.obs);
  // Every complete slot appears; counts are near uniform for 20000 draws.
  std::map<float, int> count;
  ReplayBatch big;
  rb.Sample(20000, 1, 1, big);
  for (int i = 0; i < 20000; ++i) ++count[big.obs[i * obs_size] + 7 * big.obs[i * obs_size + 1]];
  int complete = 0;
  for (int64_t s = 0; s < rb.size(); ++s) complete += rb.complete(s);
  EXPECT_EQ(static_cast<int>(count.size()), complete);
  for (const auto& [key, n] : count) {
    EXPECT_NEAR(n, 20000.0 / complete, 5 * std::sqrt(20000.0 / complete)) << key;
  }
}

TEST(ReplayBuffer, RecycledFinalObservationsAreNeverSampled) {
  // A final ring of 3 rows for frequent episode ends: old ends lose their final observation.
  const int obs_size = 2;
  ReplayBuffer rb(60, obs_size, 1, 2, /*final_capacity=*/3);
  const Naive naive = Fill(rb, 30, obs_size, 2);
  EXPECT_GT(rb.lost_final_observations(), 0);
  ReplayBatch batch;
  rb.Sample(2000, 3, 0, batch);
  // Every sampled pair (obs, next) must be a real transition of the stream.
  std::set<std::pair<float, float>> real;
  for (size_t k = 0; k < naive.obs.size(); ++k) real.insert({naive.obs[k][0], naive.next[k][0]});
  for (int i = 0; i < 2000; ++i) {
    ASSERT_TRUE(real.count({batch.obs[i * obs_size], batch.next_obs[i * obs_size]})) << i;
  }
}

TEST(ReplayBuffer, HumanoidMemoryStaysNearTheObservationBytes) {
  const int obs_size = 376, action_size = 17;
  const int64_t capacity = 20000;
  ReplayBuffer rb(capacity, obs_size, action_size, 1);
  const double obs_bytes = double(capacity) * obs_size * sizeof(float);
  EXPECT_LE(rb.MemoryBytes(), 1.15 * obs_bytes);
  EXPECT_GE(rb.MemoryBytes(), obs_bytes);
}

TEST(ReplayBuffer, RejectsBadSizes) {
  EXPECT_THROW(ReplayBuffer(0, 3, 1, 1), std::invalid_argument);
  EXPECT_THROW(ReplayBuffer(10, 3, 0, 1), std::invalid_argument);
  ReplayBuffer empty(10, 3, 1, 1);
  ReplayBatch b;
  EXPECT_THROW(empty.Sample(4, 0, 0, b), std::logic_error);
}

}  // namespace
}  // namespace bsac::algo
