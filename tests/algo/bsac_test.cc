#include "algo/bsac.h"
#include "algo/shard_arena.h"

#include <gtest/gtest.h>

#include <set>

#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <sstream>

#include "tests/algo/act_follow.h"
#include "tests/support/numeric.h"
#include "tests/support/reference_file.h"

namespace bsac::algo {
namespace {

using bsac::testing::RandomFloats;

// ---------------------------------------------------------------------------------------------
// One whole update against PyTorch (tests/reference/bsac_update.py, float64).

struct ReferenceCase {
  std::string preset, weighting, variant;
  int obs_size = 0, action_size = 0, hidden = 0, batch = 0;
  std::map<std::string, std::vector<double>> tensors;
};

std::vector<ReferenceCase> ReadReference(const std::string& path) {
  std::vector<ReferenceCase> cases;
  for (auto& r : bsac::testing::ReadReferenceFile(path, "bsac-update-reference v2", 7)) {
    ReferenceCase& c = cases.emplace_back();
    c.preset = r.fields[0];
    c.weighting = r.fields[1];
    c.variant = r.fields[2];
    c.obs_size = std::stoi(r.fields[3]);
    c.action_size = std::stoi(r.fields[4]);
    c.hidden = std::stoi(r.fields[5]);
    c.batch = std::stoi(r.fields[6]);
    c.tensors = std::move(r.tensors);
  }
  return cases;
}


class TorchReference : public ::testing::TestWithParam<int> {};

TEST_P(TorchReference, OneUpdateMatchesPyTorch) {
  const auto cases = ReadReference(std::string(BSAC_SOURCE_DIR) + "/tests/algo/bsac_update_reference.txt");
  ASSERT_LT(GetParam(), static_cast<int>(cases.size()));
  const ReferenceCase& rc = cases[GetParam()];
  SCOPED_TRACE(rc.preset + " / " + rc.weighting + " / " + rc.variant);
  auto t = [&](const std::string& name) -> const std::vector<double>& {
    const auto it = rc.tensors.find(name);
    if (it == rc.tensors.end()) throw std::runtime_error("reference lacks " + name);
    return it->second;
  };
  BsacConfig config;
  config.hidden = rc.hidden;
  config.gamma = 0.99;
  config.tau = 0.05;
  config.actor_lr = config.critic_lr = 1e-3;
  config.alpha_lr = 1e-2;
  config.initial_alpha = 0.5;
  config.weighting = ParseEntropyWeighting(rc.weighting);
  config.variant = ParseVariant(rc.variant);
  const bool v_net = config.variant == Variant::kValueNetwork;
  if (v_net) {  // the paper's fixed temperature 1 and reward scale 2
    config.auto_alpha = false;
    config.initial_alpha = 1.0;
    config.reward_scale = 2.0;
  }
  config.shard_size = 4;  // two shards, so that the reduction is part of the test
  BsacLearner learner(MakeBsnPreset(rc.preset, rc.action_size), rc.obs_size,
                      std::vector<float>(rc.action_size, 1.0f), config, 2);
  auto load = [&](kernels::ParamArena& arena, const std::string& prefix) {
    for (int i = 0; i < static_cast<int>(arena.views().size()); ++i) {
      const auto& v = t(prefix + arena.views()[i].name);
      ASSERT_EQ(static_cast<int64_t>(v.size()), arena.views()[i].size) << arena.views()[i].name;
      for (size_t j = 0; j < v.size(); ++j) arena.Param(i)[j] = static_cast<float>(v[j]);
    }
  };
  load(learner.actor_params(), "init/");
  load(learner.critic_params(), "init/");
  if (v_net) {
    load(learner.value_params(), "init/");
    learner.value_target_params().CopyValuesFrom(learner.value_params());
    EXPECT_EQ(learner.critic_target_params().size(), 0);  // no target critics in this variant
  } else {
    EXPECT_EQ(learner.value_params().size(), 0);
    learner.critic_target_params().CopyValuesFrom(learner.critic_params());
  }
  const auto& log_alpha = t("init/log_alpha");
  for (size_t k = 0; k < log_alpha.size(); ++k) learner.log_alpha()[k] = static_cast<float>(log_alpha[k]);

  const int b = rc.batch, a = rc.action_size;
  ReplayBatch batch;
  batch.batch = b;
  batch.obs.assign(t("batch/obs").begin(), t("batch/obs").end());
  batch.next_obs.assign(t("batch/next_obs").begin(), t("batch/next_obs").end());
  batch.reward.assign(t("batch/reward").begin(), t("batch/reward").end());
  batch.terminated.assign(t("batch/terminated").begin(), t("batch/terminated").end());
  batch.action.resize(size_t(a) * b);
  for (int s = 0; s < b; ++s) {
    for (int d = 0; d < a; ++d) batch.action[d * b + s] = static_cast<float>(t("batch/action")[s * a + d]);
  }
  // Noise [B x A] in env order -> [A x B] node segments.
  const DagActor& actor = learner.actor();
  auto segments = [&](const std::vector<double>& env) {
    std::vector<float> seg(size_t(a) * b);
    for (int i = 0; i < actor.spec().num_nodes(); ++i) {
      const auto& acts = actor.spec().node(i).actions;
      for (size_t j = 0; j < acts.size(); ++j) {
        for (int s = 0; s < b; ++s) seg[(actor.seg_row(i) + j) * b + s] = static_cast<float>(env[s * a + acts[j]]);
      }
    }
    return seg;
  };
  const auto next_noise = segments(t("batch/next_noise")), policy_noise = segments(t("batch/policy_noise"));
  const UpdateNoise noise{next_noise.data(), policy_noise.data()};

  const UpdateStats stats = learner.Update(batch, 0, &noise);
  EXPECT_NEAR(stats.critic_loss, t("loss/critic")[0], 1e-5 * std::abs(t("loss/critic")[0]));
  EXPECT_NEAR(stats.actor_loss, t("loss/actor")[0], 1e-5 * std::abs(t("loss/actor")[0]) + 1e-6);
  EXPECT_NEAR(stats.alpha_loss, t("loss/alpha")[0], 1e-5 * std::abs(t("loss/alpha")[0]));
  if (v_net) {
    EXPECT_NEAR(stats.value_loss, t("loss/value")[0], 1e-5 * std::abs(t("loss/value")[0]));
  }
  for (auto* arena : {&learner.critic_params(), &learner.actor_params(), &learner.value_params()}) {
    for (int i = 0; i < static_cast<int>(arena->views().size()); ++i) {
      const std::string& name = arena->views()[i].name;
      EXPECT_LE(bsac::testing::WorstRelativeToReference(arena->Grad(i), t("grad/" + name)), 1.0) << "gradient of " << name;
      EXPECT_LE(bsac::testing::WorstRelativeToReference(arena->Param(i), t("final/" + name)), 1.0) << "updated " << name;
    }
  }
  auto& target = v_net ? learner.value_target_params() : learner.critic_target_params();
  for (int i = 0; i < static_cast<int>(target.views().size()); ++i) {
    EXPECT_LE(bsac::testing::WorstRelativeToReference(target.Param(i), t("final_target/" + target.views()[i].name)), 1.0)
        << "target " << target.views()[i].name;
  }
  EXPECT_LE(bsac::testing::WorstRelativeToReference(learner.log_alpha().data(), t("final/log_alpha")), 1.0);
}

INSTANTIATE_TEST_SUITE_P(Cases, TorchReference, ::testing::Values(0, 1, 2, 3, 4, 5));

// ---------------------------------------------------------------------------------------------
// Determinism.

// Runs `updates` updates on a fixed random replay and returns all parameters, bytes included.
std::vector<float> Train(const std::string& preset, int action_size, int threads, int updates,
                         uint64_t seed, Variant variant = Variant::kTargetQ,
                         double reward_scale = 1.0, double reward_factor = 1.0,
                         int shard_size = 32, int batch_size = 100,
                         double max_grad_norm = 0.0) {
  const int obs_size = 9;
  BsacConfig config;
  config.max_grad_norm = max_grad_norm;
  config.variant = variant;
  config.reward_scale = reward_scale;
  config.hidden = 16;
  config.shard_size = shard_size;
  config.seed = seed;
  config.weighting = EntropyWeighting::kMean;
  BsacLearner learner(MakeBsnPreset(preset, action_size), obs_size,
                      std::vector<float>(action_size, 1.0f), config, threads);
  ReplayBuffer replay(512, obs_size, action_size, 1);
  for (int i = 0; i < 512; ++i) {
    const auto obs = RandomFloats(obs_size, 100 + i), next = RandomFloats(obs_size, 5000 + i),
               act = RandomFloats(action_size, 9000 + i);
    const double reward = reward_factor * std::sin(i * 0.1);
    const uint8_t term = i % 50 == 49, trunc = 0;
    replay.Add(obs.data(), act.data(), &reward, &term, &trunc, next.data());
  }
  ReplayBatch batch;
  for (int u = 0; u < updates; ++u) {
    replay.Sample(batch_size, seed, u, batch);  // 100: the last shard is partial
    learner.Update(batch, u);
  }
  std::vector<float> all(learner.actor_params().data(), learner.actor_params().data() + learner.actor_params().size());
  all.insert(all.end(), learner.critic_params().data(), learner.critic_params().data() + learner.critic_params().size());
  all.insert(all.end(), learner.critic_target_params().data(),
             learner.critic_target_params().data() + learner.critic_target_params().size());
  for (auto* arena : {&learner.value_params(), &learner.value_target_params()}) {
    all.insert(all.end(), arena->data(), arena->data() + arena->size());
  }
  all.insert(all.end(), learner.log_alpha().begin(), learner.log_alpha().end());
  return all;
}

bool BitEqual(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(BsacDeterminism, SameSeedSameParametersAfter2000Updates) {
  const auto a = Train("walker2d-5p", 6, 1, 2000, 3);
  const auto b = Train("walker2d-5p", 6, 1, 2000, 3);
  EXPECT_TRUE(BitEqual(a, b));
  const auto c = Train("walker2d-5p", 6, 1, 50, 4);
  const auto d = Train("walker2d-5p", 6, 1, 50, 3);
  EXPECT_FALSE(BitEqual(c, d));
}

TEST(BsacDeterminism, OneAndTwoThreadsAreBitIdentical) {
  const auto one = Train("humanoid-9p", 17, 1, 300, 5);
  const auto two = Train("humanoid-9p", 17, 2, 300, 5);
  EXPECT_TRUE(BitEqual(one, two));
}

// On two threads each thread steps its own copy of the networks (algo/thread_copies.h). A
// write to the learner's parameters, targets and optimiser between updates (what a checkpoint's
// load does) must reach every copy: otherwise the second thread's shards would go on with the
// old values and the two learners below would part.
TEST(BsacDeterminism, WritesBetweenUpdatesReachEveryThreadsCopy) {
  const int obs_size = 9, action_size = 6;
  BsacConfig config;
  config.hidden = 16;
  config.shard_size = 32;
  config.seed = 8;
  std::vector<std::unique_ptr<BsacLearner>> learners;
  for (int threads : {1, 2}) {
    learners.push_back(std::make_unique<BsacLearner>(MakeBsnPreset("walker2d-5p", action_size),
                                                     obs_size, std::vector<float>(6, 1.0f),
                                                     config, threads));
  }
  ReplayBuffer replay(256, obs_size, action_size, 1);
  for (int i = 0; i < 256; ++i) {
    const auto obs = RandomFloats(obs_size, 100 + i), next = RandomFloats(obs_size, 700 + i),
               act = RandomFloats(action_size, 1300 + i);
    const double reward = std::cos(i * 0.2);
    const uint8_t term = 0, trunc = 0;
    replay.Add(obs.data(), act.data(), &reward, &term, &trunc, next.data());
  }
  ReplayBatch batch;
  const auto params = [](BsacLearner& l) {
    std::vector<float> all;
    for (auto* arena : {&l.actor_params(), &l.critic_params(), &l.critic_target_params()}) {
      all.insert(all.end(), arena->data(), arena->data() + arena->size());
    }
    return all;
  };
  for (int u = 0; u < 60; ++u) {
    replay.Sample(128, 8, u, batch);
    for (auto& l : learners) {
      l->Update(batch, u);
      if (u == 29) {
        // Another state, as a load would bring: new values, targets, moments and step count.
        for (auto* arena : {&l->actor_params(), &l->critic_params(), &l->critic_target_params()}) {
          float* v = arena->data();
          for (int64_t i = 0; i < arena->size(); ++i) v[i] = 0.5f * v[i] + 0.01f;
        }
        for (kernels::Adam* opt : {&l->actor_optimizer(), &l->critic_optimizer()}) {
          for (float& m : opt->first_moment()) m = -m;
          opt->set_step_count(opt->step_count() + 100);
        }
      }
    }
    ASSERT_TRUE(BitEqual(params(*learners[0]), params(*learners[1]))) << "after update " << u;
  }
}

// An adaptive arena (the trainer's default) runs some calls on one thread and some on two;
// with a 16-call period both happen many times in 300 updates, and nothing changes.
TEST(BsacDeterminism, AdaptiveThreadCountIsBitIdentical) {
  const auto one = Train("humanoid-9p", 17, 1, 300, 5);
  ShardArena::SetAdaptiveDefault(true, 16, 2);
  const auto adaptive = Train("humanoid-9p", 17, 2, 300, 5);
  ShardArena::SetAdaptiveDefault(false);
  EXPECT_TRUE(BitEqual(one, adaptive));
}

TEST(BsacDeterminism, ValueNetworkVariantOneAndTwoThreadsAreBitIdentical) {
  const auto one = Train("walker2d-5p", 6, 1, 300, 5, Variant::kValueNetwork, 2.0);
  const auto two = Train("walker2d-5p", 6, 2, 300, 5, Variant::kValueNetwork, 2.0);
  EXPECT_TRUE(BitEqual(one, two));
  EXPECT_FALSE(BitEqual(one, Train("walker2d-5p", 6, 1, 300, 5)));  // another algorithm
}

// With gradient clipping the optimiser sums the shards, clips and steps in separate passes
// (Adam::StepSum): still bit-identical for 1 and 2 threads, and clipping changes the result.
TEST(BsacDeterminism, ClippedUpdatesOneAndTwoThreadsAreBitIdentical) {
  const auto one = Train("walker2d-5p", 6, 1, 200, 5, Variant::kTargetQ, 1.0, 1.0, 32, 100, 0.05);
  const auto two = Train("walker2d-5p", 6, 2, 200, 5, Variant::kTargetQ, 1.0, 1.0, 32, 100, 0.05);
  EXPECT_TRUE(BitEqual(one, two));
  EXPECT_FALSE(BitEqual(one, Train("walker2d-5p", 6, 1, 200, 5)));
}

// The default shard size (0) is 128 up to batch 512 and a quarter of the batch above, in
// multiples of 16; updates with it equal those with that size given, and differ from another.
TEST(BsacDeterminism, DefaultShardSizeIsAQuarterOfLargeBatches) {
  EXPECT_EQ(BsacLearner::AutoShardSize(1), 128);
  EXPECT_EQ(BsacLearner::AutoShardSize(256), 128);
  EXPECT_EQ(BsacLearner::AutoShardSize(512), 128);
  EXPECT_EQ(BsacLearner::AutoShardSize(1024), 256);
  EXPECT_EQ(BsacLearner::AutoShardSize(1030), 272);
  EXPECT_EQ(BsacLearner::AutoShardSize(4096), 1024);
  const auto automatic = Train("hopper-3p", 3, 2, 5, 5, Variant::kTargetQ, 1.0, 1.0, 0, 1030);
  EXPECT_TRUE(BitEqual(automatic,
                       Train("hopper-3p", 3, 1, 5, 5, Variant::kTargetQ, 1.0, 1.0, 272, 1030)));
  EXPECT_FALSE(BitEqual(automatic,
                        Train("hopper-3p", 3, 1, 5, 5, Variant::kTargetQ, 1.0, 1.0, 128, 1030)));
  EXPECT_TRUE(BitEqual(Train("hopper-3p", 3, 1, 5, 5, Variant::kTargetQ, 1.0, 1.0, 0, 256),
                       Train("hopper-3p", 3, 2, 5, 5, Variant::kTargetQ, 1.0, 1.0, 128, 256)));
}

// Reward scale k on rewards r trains exactly as scale 1 on rewards k r (k a power of two, so
// that k r is exact in float), and not as scale 1 on r.
TEST(BsacLearner, RewardScaleMultipliesTheRewards) {
  for (Variant v : {Variant::kTargetQ, Variant::kValueNetwork}) {
    SCOPED_TRACE(ToString(v));
    const auto scaled = Train("hopper-3p", 3, 1, 40, 7, v, 2.0, 1.0);
    EXPECT_TRUE(BitEqual(scaled, Train("hopper-3p", 3, 1, 40, 7, v, 1.0, 2.0)));
    EXPECT_FALSE(BitEqual(scaled, Train("hopper-3p", 3, 1, 40, 7, v, 1.0, 1.0)));
  }
}

TEST(BsacLearner, VariantNames) {
  EXPECT_EQ(ParseVariant("v-network"), Variant::kValueNetwork);
  EXPECT_EQ(ToString(ParseVariant("target-q")), "target-q");
  try {
    ParseVariant("v1");
    FAIL() << "an unknown variant was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("known: target-q, v-network"), std::string::npos);
  }
}

TEST(BsacLearner, PerNodeTemperaturesMoveIndependently) {
  BsacConfig config;
  config.hidden = 16;
  config.weighting = EntropyWeighting::kPerNode;
  BsacLearner learner(MakeBsnPreset("walker2d-5p", 6), 5, std::vector<float>(6, 1.0f), config, 1);
  ASSERT_EQ(learner.log_alpha().size(), 5u);
  ReplayBuffer replay(64, 5, 6, 1);
  for (int i = 0; i < 64; ++i) {
    const auto obs = RandomFloats(5, i), act = RandomFloats(6, 100 + i);
    const double r = 1;
    const uint8_t no = 0;
    replay.Add(obs.data(), act.data(), &r, &no, &no, obs.data());
  }
  ReplayBatch batch;
  replay.Sample(32, 0, 0, batch);
  UpdateStats stats;
  for (int u = 0; u < 20; ++u) stats = learner.Update(batch, u);
  ASSERT_EQ(stats.alpha.size(), 5u);
  // hips (2 actions) has target entropy -2, the others -1: their temperatures differ.
  EXPECT_NE(stats.alpha[0], stats.alpha[1]);
  for (double e : stats.entropy) EXPECT_TRUE(std::isfinite(e));
}

// The per-node temperatures reach the metrics by node: humanoid-9p evaluates its nodes in
// another order than its spec lists them (log_alpha is in evaluation order).
TEST(BsacLearner, PerNodeTemperaturesAreReportedByNode) {
  BsacConfig config;
  config.hidden = 16;
  config.weighting = EntropyWeighting::kPerNode;
  BsacLearner learner(MakeBsnPreset("humanoid-9p", 17), 5, std::vector<float>(17, 1.0f), config,
                      1);
  const int m = learner.actor().spec().num_nodes();
  ReplayBuffer replay(64, 5, 17, 1);
  for (int i = 0; i < 64; ++i) {
    const auto obs = RandomFloats(5, i), act = RandomFloats(17, 100 + i);
    const double r = 1;
    const uint8_t no = 0;
    replay.Add(obs.data(), act.data(), &r, &no, &no, obs.data());
  }
  ReplayBatch batch;
  replay.Sample(32, 0, 0, batch);
  UpdateStats stats;
  for (int u = 0; u < 20; ++u) stats = learner.Update(batch, u);
  ASSERT_EQ(static_cast<int>(stats.alpha.size()), m);
  int reordered = 0;
  for (int i = 0; i < m; ++i) {
    const int k = learner.actor().eval_position(i);
    reordered += k != i;
    EXPECT_DOUBLE_EQ(stats.alpha[i], std::exp(double{learner.log_alpha()[k]})) << i;
  }
  EXPECT_GT(reordered, 0);
  // Nodes of different sizes have moved apart: the check above is not between equal values.
  std::set<double> distinct(stats.alpha.begin(), stats.alpha.end());
  EXPECT_GT(distinct.size(), 1u);
}

// The target entropy -|A| in tanh space is -|A| + sum log(scale) in the env's units (by hand:
// Humanoid-like scales of 0.4), per node with per-node temperatures; the env space keeps -|A|.
TEST(BsacLearner, SquashedEntropySpaceShiftsTheTargetByTheActionScale) {
  const std::vector<float> scale = {0.4f, 0.4f, 0.4f, 0.4f, 0.4f, 0.4f};
  BsacConfig config;
  config.hidden = 16;
  BsacLearner env(MakeBsnPreset("walker2d-5p", 6), 5, scale, config, 1);
  ASSERT_EQ(env.target_entropy().size(), 1u);
  EXPECT_FLOAT_EQ(env.target_entropy()[0], -6.0f);
  config.entropy_space = EntropySpace::kSquashed;
  BsacLearner sq(MakeBsnPreset("walker2d-5p", 6), 5, scale, config, 1);
  EXPECT_NEAR(sq.target_entropy()[0], -6.0 + 6 * std::log(0.4), 1e-5);
  config.weighting = EntropyWeighting::kPerNode;
  BsacLearner per(MakeBsnPreset("walker2d-5p", 6), 5, scale, config, 1);
  ASSERT_EQ(per.target_entropy().size(), 5u);
  // Evaluation order starts with the hips node (actions 0 and 3), then one-action nodes.
  EXPECT_NEAR(per.target_entropy()[0], -2.0 + 2 * std::log(0.4), 1e-5);
  EXPECT_NEAR(per.target_entropy()[1], -1.0 + std::log(0.4), 1e-5);
}

// One env with two threads: a large actor splits its forward over them (ActTasks), and the
// actions are those of one thread, bit for bit, stochastic or not.
TEST(BsacLearner, ActOnTwoThreadsEqualsOneThread) {
  BsacConfig config;
  config.seed = 3;
  const auto obs = RandomFloats(376, 1);
  std::vector<std::vector<float>> actions;
  for (const int threads : {1, 2}) {
    BsacLearner learner(MakeBsnPreset("humanoid-5p", 17), 376, std::vector<float>(17, 1.0f),
                        config, threads);
    std::vector<float> a(17), b(17);
    for (int i = 0; i < 3; ++i) learner.Act(obs.data(), 1, true, 0, a.data());
    learner.Act(obs.data(), 1, false, 5, b.data());
    EXPECT_EQ(learner.ActTasks(), threads);
    a.insert(a.end(), b.begin(), b.end());
    actions.push_back(a);
  }
  EXPECT_EQ(actions[0], actions[1]);
  EXPECT_NE(std::vector<float>(actions[0].begin(), actions[0].begin() + 17),
            std::vector<float>(actions[0].begin() + 17, actions[0].end()));
}

// Batch-1 actions follow the actor through 20 updates and a write (tests/algo/act_follow.h).
TEST(BsacLearner, BatchOneActionsFollowTheActorsChanges) {
  BsacConfig config;
  config.hidden = 16;
  config.shard_size = 32;
  config.actor_lr = 1e-2;
  BsacLearner learner(MakeBsnPreset("hopper-3p", 3), 11, std::vector<float>(3, 1.0f), config, 1);
  ReplayBuffer replay(256, 11, 3, 1);
  for (int i = 0; i < 256; ++i) {
    const auto o = RandomFloats(11, 100 + i), next = RandomFloats(11, 5000 + i),
               act = RandomFloats(3, 9000 + i);
    const double reward = std::sin(i * 0.1);
    const uint8_t term = 0, trunc = 0;
    replay.Add(o.data(), act.data(), &reward, &term, &trunc, next.data());
  }
  bsac::testing::ExpectBatchOneActionsFollowTheActor(
      learner, learner.actor_params(), RandomFloats(11, 1), [&] {
        ReplayBatch batch;
        for (int u = 0; u < 20; ++u) {
          replay.Sample(64, 1, u, batch);
          learner.Update(batch, u);
        }
      });
}

TEST(BsacLearner, ActIsDeterministicWithoutNoise) {
  BsacConfig config;
  config.hidden = 16;
  BsacLearner learner(MakeBsnPreset("hopper-3p", 3), 11, std::vector<float>(3, 1.0f), config, 1);
  const auto obs = RandomFloats(2 * 11, 1);
  std::vector<float> a(6), b(6), c(6);
  learner.Act(obs.data(), 2, true, 0, a.data());
  learner.Act(obs.data(), 2, true, 1, b.data());
  learner.Act(obs.data(), 2, false, 1, c.data());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  for (float v : c) EXPECT_LE(std::abs(v), 1.0f);
}

}  // namespace
}  // namespace bsac::algo
