#include "algo/td3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <random>

#include "algo/bsn.h"
#include "algo/registry.h"
#include "tests/algo/act_follow.h"
#include "tests/support/numeric.h"
#include "tests/support/reference_file.h"

namespace bsac::algo {
namespace {

struct Case {
  std::string preset, algo;
  int obs_size = 0, action_size = 0, hidden = 0, batch = 0;
  std::map<std::string, std::vector<double>> tensors;
  const std::vector<double>& operator[](const std::string& name) const {
    const auto it = tensors.find(name);
    if (it == tensors.end()) throw std::runtime_error("reference lacks " + name);
    return it->second;
  }
};

std::vector<Case> ReadCases(const std::string& path) {
  std::vector<Case> cases;
  for (auto& r : bsac::testing::ReadReferenceFile(path, "td3-update-reference v1", 6)) {
    Case& c = cases.emplace_back();
    c.preset = r.fields[0];
    c.algo = r.fields[1];
    c.obs_size = std::stoi(r.fields[2]);
    c.action_size = std::stoi(r.fields[3]);
    c.hidden = std::stoi(r.fields[4]);
    c.batch = std::stoi(r.fields[5]);
    c.tensors = std::move(r.tensors);
  }
  return cases;
}


Td3Config ReferenceConfig(const Case& rc) {
  Td3Config c = rc.algo == "ddpg" ? DdpgDefaults() : Td3Config{};
  c.hidden = rc.hidden;
  c.gamma = 0.99;
  c.tau = 0.05;
  c.actor_lr = c.critic_lr = 1e-3;
  c.noise_clip = 0.3;
  c.shard_size = 4;  // two shards, so that the reduction is part of the test
  return c;
}

class Td3Reference : public ::testing::TestWithParam<int> {};

// Two updates (TD3: the first without the actor, the second with it and the targets; DDPG:
// both with) against PyTorch in float64 (tests/reference/td3_update.py).
TEST_P(Td3Reference, TwoUpdatesMatchPyTorch) {
  const auto cases = ReadCases(std::string(BSAC_SOURCE_DIR) + "/tests/algo/td3_update_reference.txt");
  ASSERT_LT(GetParam(), static_cast<int>(cases.size()));
  const Case& rc = cases[GetParam()];
  SCOPED_TRACE(rc.preset + " / " + rc.algo);
  Td3Learner learner(MakeBsnPreset(rc.preset, rc.action_size), rc.obs_size,
                     std::vector<float>(rc.action_size, 1.0f), ReferenceConfig(rc), 2);
  auto load = [&](kernels::ParamArena& arena, const std::string& prefix) {
    for (int i = 0; i < static_cast<int>(arena.views().size()); ++i) {
      const auto& v = rc[prefix + arena.views()[i].name];
      ASSERT_EQ(static_cast<int64_t>(v.size()), arena.views()[i].size) << arena.views()[i].name;
      for (size_t j = 0; j < v.size(); ++j) arena.Param(i)[j] = static_cast<float>(v[j]);
    }
  };
  load(learner.actor_params(), "init/");
  load(learner.critic_params(), "init/");
  learner.actor_target_params().CopyValuesFrom(learner.actor_params());
  learner.critic_target_params().CopyValuesFrom(learner.critic_params());

  const int b = rc.batch, a = rc.action_size;
  ReplayBatch batch;
  batch.batch = b;
  batch.obs.assign(rc["batch/obs"].begin(), rc["batch/obs"].end());
  batch.next_obs.assign(rc["batch/next_obs"].begin(), rc["batch/next_obs"].end());
  batch.reward.assign(rc["batch/reward"].begin(), rc["batch/reward"].end());
  batch.terminated.assign(rc["batch/terminated"].begin(), rc["batch/terminated"].end());
  batch.action.resize(size_t(a) * b);
  for (int s = 0; s < b; ++s) {
    for (int d = 0; d < a; ++d) batch.action[d * b + s] = static_cast<float>(rc["batch/action"][s * a + d]);
  }
  for (int u = 0; u < 2; ++u) {
    const auto& eps = rc["batch/eps" + std::to_string(u)];
    const std::vector<float> noise(eps.begin(), eps.end());
    const Td3Stats st = learner.Update(batch, u, noise.data());
    EXPECT_NEAR(st.critic_loss, rc["loss/critic" + std::to_string(u)][0],
                1e-5 * (1 + std::abs(rc["loss/critic" + std::to_string(u)][0])));
    const std::string actor_loss = "loss/actor" + std::to_string(u);
    if (rc.tensors.count(actor_loss)) {
      EXPECT_NEAR(st.actor_loss, rc[actor_loss][0], 1e-5 * (1 + std::abs(rc[actor_loss][0])));
    }
  }
  auto compare = [&](kernels::ParamArena& arena, const std::string& prefix) {
    for (int i = 0; i < static_cast<int>(arena.views().size()); ++i) {
      const auto& view = arena.views()[i];
      EXPECT_LE(bsac::testing::WorstRelativeToReference(arena.Param(i), rc[prefix + view.name]), 1.0) << prefix << view.name;
    }
  };
  compare(learner.actor_params(), "after/");
  compare(learner.critic_params(), "after/");
  compare(learner.actor_target_params(), "target/");
  compare(learner.critic_target_params(), "target/");
}

INSTANTIATE_TEST_SUITE_P(Cases, Td3Reference, ::testing::Values(0, 1, 2));

ReplayBatch RandomBatch(int obs_size, int action_size, int batch, uint32_t seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<float> n;
  ReplayBatch rb;
  rb.batch = batch;
  for (int i = 0; i < batch * obs_size; ++i) rb.obs.push_back(n(gen)), rb.next_obs.push_back(n(gen));
  for (int i = 0; i < batch * action_size; ++i) rb.action.push_back(std::tanh(n(gen)));
  for (int i = 0; i < batch; ++i) rb.reward.push_back(n(gen)), rb.terminated.push_back(i % 7 == 0);
  return rb;
}

// The shard split is fixed: 1 and 2 threads give the same bits. And TD3's actor waits for
// every second update, DDPG's moves at every one.
TEST(Td3Learner, ThreadCountDoesNotChangeTheBitsAndTheDelayHolds) {
  const auto run = [](const Td3Config& c, int threads, int updates) {
    Td3Learner l(MakeBsnPreset("hopper-3p", 3), 11, {1, 1, 1}, c, threads);
    for (int u = 0; u < updates; ++u) l.Update(RandomBatch(11, 3, 256, u), u);
    std::vector<float> all(l.actor_params().data(), l.actor_params().data() + l.actor_params().size());
    all.insert(all.end(), l.critic_params().data(), l.critic_params().data() + l.critic_params().size());
    all.insert(all.end(), l.critic_target_params().data(),
               l.critic_target_params().data() + l.critic_target_params().size());
    return all;
  };
  Td3Config c;
  c.hidden = 32;
  EXPECT_EQ(run(c, 1, 3), run(c, 2, 3));
  const auto actor_of = [](const Td3Config& cfg, int updates) {
    Td3Learner l(MakeBsnPreset("hopper-3p", 3), 11, {1, 1, 1}, cfg, 1);
    for (int u = 0; u < updates; ++u) l.Update(RandomBatch(11, 3, 64, u), u);
    return std::vector<float>(l.actor_params().data(), l.actor_params().data() + l.actor_params().size());
  };
  EXPECT_EQ(actor_of(c, 0), actor_of(c, 1));  // TD3: no actor step after the first update
  EXPECT_NE(actor_of(c, 1), actor_of(c, 2));
  Td3Config d = DdpgDefaults();
  d.hidden = 32;
  EXPECT_NE(actor_of(d, 0), actor_of(d, 1));  // DDPG: every update
}

// On two threads each thread steps its own copy of the actor, the critics and their targets
// (algo/thread_copies.h). A write between updates (values, moments, step count, as a load does)
// must reach every copy, and a smaller batch of one shard in between (the originals alone, the
// other shards' gradient buffers left to zero) must change nothing either: 1 and 2 threads stay
// equal through it all, actor steps and Polyak included (policy delay 2). The third learner's
// adaptive arena switches between one thread (the originals step alone, the copies catch up)
// and two every few calls.
TEST(Td3Learner, TwoThreadsFollowWritesAndBatchChanges) {
  Td3Config c;
  c.hidden = 256;  // shards long enough for the second thread to take one
  std::vector<std::unique_ptr<Td3Learner>> learners;
  for (int threads : {1, 2, 2}) {
    if (learners.size() == 2) ShardArena::SetAdaptiveDefault(true, 8, 2);
    learners.push_back(
        std::make_unique<Td3Learner>(MakeBsnPreset("hopper-3p", 3), 11, std::vector<float>{1, 1, 1},
                                     c, threads));
    ShardArena::SetAdaptiveDefault(false);
  }
  const auto all = [](Td3Learner& l) {
    std::vector<float> v;
    for (auto* a : {&l.actor_params(), &l.critic_params(), &l.actor_target_params(),
                    &l.critic_target_params()}) {
      v.insert(v.end(), a->data(), a->data() + a->size());
    }
    return v;
  };
  for (int u = 0; u < 24; ++u) {
    const int batch = u == 9 ? 64 : 256;
    for (auto& l : learners) {
      l->Update(RandomBatch(11, 3, batch, u), u);
      if (u == 4) {
        for (auto* a : {&l->actor_params(), &l->critic_target_params()}) {
          float* v = a->data();
          for (int64_t i = 0; i < a->size(); ++i) v[i] = 0.9f * v[i] - 0.02f;
        }
        for (float& m : l->critic_optimizer().first_moment()) m *= 0.5f;
        l->critic_optimizer().set_step_count(l->critic_optimizer().step_count() + 50);
      }
    }
    ASSERT_EQ(all(*learners[0]), all(*learners[1])) << "after update " << u;
    ASSERT_EQ(all(*learners[0]), all(*learners[2])) << "adaptive, after update " << u;
  }
}

// Batch-1 actions follow the actor through 20 updates (10 actor steps) and a write
// (tests/algo/act_follow.h).
TEST(Td3Learner, BatchOneActionsFollowTheActorsChanges) {
  Td3Config c;
  c.hidden = 32;
  c.actor_lr = 1e-2;
  Td3Learner l(MakeBsnPreset("hopper-3p", 3), 11, {1, 1, 1}, c, 1);
  bsac::testing::ExpectBatchOneActionsFollowTheActor(
      l, l.actor_params(), bsac::testing::RandomFloats(11, 1), [&] {
        for (int u = 0; u < 20; ++u) l.Update(RandomBatch(11, 3, 64, u), u);
      });
}

// Exploration adds clipped Gaussian noise to the deterministic action; the deterministic action
// is tanh of the mean head (its log-std rows never enter).
TEST(Td3Learner, ExplorationIsTheDeterministicActionPlusClippedNoise) {
  Td3Config c;
  c.hidden = 32;
  c.random_steps = 0;
  c.exploration_noise = 0.1;
  Td3Learner l(MakeBsnPreset("sac", 3), 11, {1, 1, 1}, c, 1);
  std::vector<float> obs(11, 0.3f), det(3), noisy(3);
  l.Act(obs.data(), 1, true, 0, det.data());
  l.Explore(obs.data(), 1, 7, noisy.data());
  double diff = 0;
  for (int d = 0; d < 3; ++d) {
    EXPECT_LE(std::abs(noisy[d]), 1.0f);
    EXPECT_LT(std::abs(noisy[d] - det[d]), 0.6f);  // 6 sigma
    diff += std::abs(noisy[d] - det[d]);
  }
  EXPECT_GT(diff, 0.0);
  // The same step draws the same noise.
  std::vector<float> again(3);
  l.Explore(obs.data(), 1, 7, again.data());
  EXPECT_EQ(again, noisy);
}

// update_schedule = episode: no update within an episode, so the policy is fixed there; at each
// episode's end (terminated or truncated) as many updates as the every-step schedule has made
// by that step.
TEST(OffPolicySchedule, EpisodeEndRunsTheUpdatesDueAtOnceAndHoldsThePolicy) {
  Td3Config c;
  c.hidden = 32;
  c.batch = 16;
  c.random_steps = 0;
  c.policy_delay = 1;
  c.actor_lr = 1e-2;
  Td3Config e = c;
  e.update_schedule = UpdateSchedule::kEpisodeEnd;
  const BsnSpec spec = MakeBsnPreset("sac", 3);
  Td3Learner every(spec, 11, {1, 1, 1}, c, 1, 1), at_end(spec, 11, {1, 1, 1}, e, 1, 1);
  std::mt19937 gen(3);
  std::normal_distribution<float> n;
  std::vector<float> obs(11), next(11), action(3), probe(11, 0.2f);
  double reward = 0;
  uint8_t terminated = 0, truncated = 0;
  const auto act = [&](Td3Learner& l) {
    std::vector<float> a(3);
    l.Act(probe.data(), 1, true, 0, a.data());
    return a;
  };
  // Episodes of 20 (terminated), 33 (truncated) and 12 steps (terminated); learning starts at
  // the batch size, 16 transitions.
  const std::vector<int> ends = {20, 53, 65};
  std::vector<float> held = act(at_end);
  int64_t step = 0;
  for (const int end : ends) {
    while (step < end) {
      for (auto& x : obs) x = n(gen);
      for (auto& x : next) x = n(gen);
      for (auto& x : action) x = std::tanh(n(gen));
      reward = n(gen);
      ++step;
      terminated = step == end && end != 53;
      truncated = step == end && end == 53;
      Transitions t;
      t.obs = obs.data();
      t.action = action.data();
      t.reward = &reward;
      t.terminated = &terminated;
      t.truncated = &truncated;
      t.final_obs = next.data();
      t.next_obs = next.data();
      for (Td3Learner* l : {&every, &at_end}) {
        l->Observe(t);
        l->Learn(step);
      }
      ASSERT_EQ(every.updates(), UpdatesDue(step, 16, 1, 1.0)) << step;
      if (step < end) {
        ASSERT_EQ(act(at_end), held) << "the policy moved within the episode, step " << step;
      } else {
        ASSERT_EQ(at_end.updates(), every.updates()) << "episode end at " << step;
        EXPECT_NE(act(at_end), held) << step;
        held = act(at_end);
      }
    }
  }
  EXPECT_EQ(at_end.updates(), 65 - 16 + 1);
}

TEST(Td3Registry, DdpgIsTd3WithOneCriticNoSmoothingAndNoDelay) {
  const auto s = FindAlgorithm("ddpg").defaults();
  const Td3Config& d = SettingsOf<Td3Config>(*s);
  EXPECT_FALSE(d.twin_critics);
  EXPECT_EQ(d.policy_delay, 1);
  EXPECT_EQ(d.policy_noise, 0.0);
  const auto t = FindAlgorithm("td3").defaults();
  const Td3Config& c = SettingsOf<Td3Config>(*t);
  EXPECT_TRUE(c.twin_critics);
  EXPECT_EQ(c.policy_delay, 2);
  EXPECT_EQ(c.random_steps, 25000);  // the authors' start steps
}

}  // namespace
}  // namespace bsac::algo
