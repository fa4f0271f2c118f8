// The pool: determinism over thread counts and sync/async stepping, seeding, autoreset against a
// lone Env with the same stream, divergence handling, and rejection of bad input.
#include "vecenv/pool.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "vecenv/registry.h"

namespace bsac::vecenv {
namespace {

// Action of env `env` at its step `k`, uniform in the control range: a pure function, so that
// sync and async stepping can feed each env the same sequence.
std::vector<float> ActionFor(const TaskSpec& spec, int env, int k) {
  Rng rng = Rng::ForStream(12345, static_cast<std::uint64_t>(env) * 1000003 + k);
  std::vector<float> a(spec.action_size);
  for (int j = 0; j < spec.action_size; ++j) {
    a[j] = static_cast<float>(rng.Uniform(spec.action_low[j], spec.action_high[j]));
  }
  return a;
}

std::vector<float> BatchActions(const TaskSpec& spec, int num_envs, int k) {
  std::vector<float> all;
  for (int i = 0; i < num_envs; ++i) {
    const auto a = ActionFor(spec, i, k);
    all.insert(all.end(), a.begin(), a.end());
  }
  return all;
}

// One env's results of one step, as bytes, for memcmp-exact comparisons.
std::string RowBytes(const Batch& b, int row, int obs_size) {
  std::string s;
  auto add = [&](const void* p, std::size_t n) { s.append(static_cast<const char*>(p), n); };
  add(&b.obs[row * obs_size], obs_size * sizeof(float));
  add(&b.final_obs[row * obs_size], obs_size * sizeof(float));
  add(&b.reward[row], sizeof(double));
  add(&b.terminated[row], 1);
  add(&b.truncated[row], 1);
  add(&b.episode_return[row], sizeof(double));
  add(&b.episode_length[row], sizeof(std::int32_t));
  return s;
}

// Per env, per step: the bytes of its results over `steps` sync steps.
std::vector<std::vector<std::string>> RunSync(const PoolOptions& options, int steps) {
  Pool pool(options);
  pool.Reset();
  std::vector<std::vector<std::string>> rows(options.num_envs);
  for (int k = 0; k < steps; ++k) {
    pool.Step(BatchActions(pool.spec(), options.num_envs, k));
    const Batch b = pool.outputs();
    for (int i = 0; i < options.num_envs; ++i) rows[i].push_back(RowBytes(b, i, pool.spec().obs_size));
  }
  return rows;
}

TEST(Pool, ThreadCountsGiveBitIdenticalResults) {
  for (const char* task : {"Hopper-v2", "Humanoid-v4"}) {
    PoolOptions options{.task = task, .num_envs = 7, .num_threads = 1, .seed = 5};
    const auto one = RunSync(options, 120);
    options.num_threads = 2;
    const auto two = RunSync(options, 120);
    options.num_threads = 3;
    const auto three = RunSync(options, 120);
    for (int i = 0; i < options.num_envs; ++i) {
      for (std::size_t k = 0; k < one[i].size(); ++k) {
        ASSERT_EQ(one[i][k].size(), two[i][k].size());
        ASSERT_EQ(std::memcmp(one[i][k].data(), two[i][k].data(), one[i][k].size()), 0)
            << task << " env " << i << " step " << k << " T=1 vs T=2";
        ASSERT_EQ(std::memcmp(one[i][k].data(), three[i][k].data(), one[i][k].size()), 0)
            << task << " env " << i << " step " << k << " T=1 vs T=3";
      }
    }
  }
}

TEST(Pool, SyncAndAsyncGiveBitIdenticalResults) {
  const int kSteps = 100;
  for (int threads : {1, 2}) {
    PoolOptions options{.task = "Hopper-v4", .num_envs = 8, .num_threads = threads,
                        .batch_size = 3, .seed = 21};
    const auto sync = RunSync(options, kSteps);
    Pool pool(options);
    pool.Reset();
    const TaskSpec& spec = pool.spec();
    std::vector<int> count(options.num_envs, 0);  // steps sent per env
    std::vector<std::vector<std::string>> rows(options.num_envs);
    auto send = [&](const std::vector<int>& ids) {
      std::vector<float> actions;
      for (int i : ids) {
        const auto a = ActionFor(spec, i, count[i]++);
        actions.insert(actions.end(), a.begin(), a.end());
      }
      pool.Send(actions, ids);
    };
    std::vector<int> all(options.num_envs);
    for (int i = 0; i < options.num_envs; ++i) all[i] = i;
    send(all);
    int done = 0;
    std::set<int> seen_in_batch;
    while (done < options.num_envs) {
      const Batch b = pool.Recv();
      ASSERT_EQ(b.size, 3);
      std::vector<int> ids(b.env_ids.begin(), b.env_ids.end());
      seen_in_batch = std::set<int>(ids.begin(), ids.end());
      EXPECT_EQ(seen_in_batch.size(), ids.size()) << "an env twice in one batch";
      for (int r = 0; r < b.size; ++r) {
        const int i = ids[r];
        rows[i].push_back(RowBytes(b, r, spec.obs_size));
        if (static_cast<int>(rows[i].size()) == kSteps) ++done;
      }
      send(ids);  // envs past kSteps keep running, so that Recv always has enough pending
    }
    for (int i = 0; i < options.num_envs; ++i) {
      for (int k = 0; k < kSteps; ++k) {
        ASSERT_EQ(rows[i][k], sync[i][k]) << "T=" << threads << " env " << i << " step " << k;
      }
    }
  }
}

TEST(Pool, SeedsGiveOwnStreams) {
  PoolOptions options{.task = "Walker2d-v4", .num_envs = 3, .seed = 1};
  Pool a(options), b(options);
  options.seed = 2;
  Pool c(options);
  a.Reset();
  b.Reset();
  c.Reset();
  const std::size_t n = a.obs().size() * sizeof(float);
  EXPECT_EQ(std::memcmp(a.obs().data(), b.obs().data(), n), 0);
  EXPECT_NE(std::memcmp(a.obs().data(), c.obs().data(), n), 0);
  // Envs of one pool differ from one another, and env i uses stream (seed, i).
  const int o = a.spec().obs_size;
  EXPECT_NE(std::memcmp(&a.obs()[0], &a.obs()[o], o * sizeof(float)), 0);
  auto lone = MakeEnv("Walker2d-v4", 1, 2);
  std::vector<float> obs(o);
  lone->Reset(obs.data());
  EXPECT_EQ(std::memcmp(obs.data(), &a.obs()[2 * o], o * sizeof(float)), 0);
  EXPECT_EQ(lone->rng().State(), a.env(2).rng().State());
}

// The pool against lone Envs with the same streams: final_obs is what the step returned, obs
// the reset observation when the episode ended, and the episode totals are right.
void CheckAutoreset(const char* task, int steps, bool expect_truncation) {
  const int kEnvs = 3;
  Pool pool({.task = task, .num_envs = kEnvs, .num_threads = 2, .seed = 9});
  pool.Reset();
  const TaskSpec& spec = pool.spec();
  const int o = spec.obs_size;
  std::vector<std::unique_ptr<Env>> lone;
  std::vector<std::vector<float>> lone_obs(kEnvs, std::vector<float>(o));
  std::vector<double> returns(kEnvs, 0.0);
  std::vector<int> lengths(kEnvs, 0);
  for (int i = 0; i < kEnvs; ++i) {
    lone.push_back(MakeEnv(task, 9, i));
    lone[i]->Reset(lone_obs[i].data());
    EXPECT_EQ(std::memcmp(lone_obs[i].data(), &pool.obs()[i * o], o * sizeof(float)), 0);
  }
  int ended = 0, truncations = 0;
  for (int k = 0; k < steps; ++k) {
    pool.Step(BatchActions(spec, kEnvs, k));
    for (int i = 0; i < kEnvs; ++i) {
      const StepResult r = lone[i]->Step(ActionFor(spec, i, k).data(), lone_obs[i].data());
      returns[i] += r.reward;
      ++lengths[i];
      ASSERT_EQ(std::memcmp(lone_obs[i].data(), &pool.final_obs()[i * o], o * sizeof(float)), 0);
      ASSERT_EQ(pool.reward()[i], r.reward);
      ASSERT_EQ(pool.terminated()[i], r.terminated);
      ASSERT_EQ(pool.truncated()[i], r.truncated);
      ASSERT_EQ(pool.episode_return()[i], returns[i]);
      ASSERT_EQ(pool.episode_length()[i], lengths[i]);
      if (r.terminated || r.truncated) {
        ++ended;
        truncations += r.truncated;
        EXPECT_NE(std::memcmp(&pool.obs()[i * o], &pool.final_obs()[i * o], o * sizeof(float)),
                  0);
        lone[i]->Reset(lone_obs[i].data());
        returns[i] = 0;
        lengths[i] = 0;
      }
      ASSERT_EQ(std::memcmp(lone_obs[i].data(), &pool.obs()[i * o], o * sizeof(float)), 0)
          << task << " env " << i << " step " << k;
    }
  }
  EXPECT_GT(ended, 0) << task;
  if (expect_truncation) {
    EXPECT_GT(truncations, 0) << task;
  }
}

TEST(Pool, AutoresetOnTermination) { CheckAutoreset("Hopper-v2", 150, false); }
TEST(Pool, AutoresetOnTruncation) { CheckAutoreset("Reacher-v4", 120, true); }

TEST(Pool, DivergenceEndsTheEpisodeAndIsCounted) {
  Pool pool({.task = "Hopper-v2", .num_envs = 2, .num_threads = 2, .seed = 3});
  pool.Reset();
  const TaskSpec& spec = pool.spec();
  const int o = spec.obs_size;
  std::vector<float> zero(2 * spec.action_size, 0.0f);
  pool.Step(zero);
  std::vector<double> qpos(spec.nq), qvel(spec.nv);
  pool.env(0).GetState(qpos.data(), qvel.data());
  std::vector<float> last(o);
  for (double& v : qvel) v = 1e9;  // finite, but the accelerations overflow: mjWARN_BADQACC
  pool.env(0).SetState(qpos.data(), qvel.data());
  pool.env(0).Observe(last.data());
  EXPECT_EQ(pool.divergence_count(), 0u);
  pool.Step(zero);
  EXPECT_EQ(pool.divergence_count(), 1u);
  EXPECT_EQ(pool.terminated()[0], 1);
  EXPECT_EQ(pool.reward()[0], 0.0);
  EXPECT_EQ(std::memcmp(&pool.final_obs()[0], last.data(), o * sizeof(float)), 0)
      << "final_obs is the last valid observation";
  EXPECT_EQ(pool.terminated()[1], 0) << "the other env is untouched";
  // The env starts a fresh episode.
  EXPECT_EQ(pool.env(0).episode_step(), 0);
  pool.Step(zero);
  EXPECT_EQ(pool.episode_length()[0], 1);

  // A NaN velocity (MuJoCo's mjWARN_BADQVEL check) is handled the same way.
  pool.env(1).GetState(qpos.data(), qvel.data());
  qvel[0] = std::numeric_limits<double>::quiet_NaN();
  pool.env(1).SetState(qpos.data(), qvel.data());
  pool.Step(zero);
  EXPECT_EQ(pool.divergence_count(), 2u);
  EXPECT_EQ(pool.terminated()[1], 1);
}

// Snapshot of every env's state and the pool's outputs.
std::string PoolState(Pool& pool) {
  std::string s;
  const TaskSpec& spec = pool.spec();
  std::vector<double> qpos(spec.nq), qvel(spec.nv);
  for (int i = 0; i < pool.num_envs(); ++i) {
    pool.env(i).GetState(qpos.data(), qvel.data());
    s.append(reinterpret_cast<const char*>(qpos.data()), qpos.size() * sizeof(double));
    s.append(reinterpret_cast<const char*>(qvel.data()), qvel.size() * sizeof(double));
    s += pool.env(i).rng().State();
    s += std::to_string(pool.env(i).episode_step());
  }
  const Batch b = pool.outputs();
  for (int i = 0; i < b.size; ++i) s += RowBytes(b, i, spec.obs_size);
  return s;
}

std::string ThrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

TEST(Pool, RejectsBadInputWithoutChangingState) {
  Pool pool({.task = "Hopper-v4", .num_envs = 4, .num_threads = 2, .batch_size = 2, .seed = 1});
  pool.Reset();
  const TaskSpec& spec = pool.spec();
  pool.Step(BatchActions(spec, 4, 0));
  const std::string before = PoolState(pool);

  std::vector<float> short_batch(4 * 3 - 1, 0.0f);
  std::string msg = ThrownMessage([&] { pool.Step(short_batch); });
  EXPECT_NE(msg.find("11"), std::string::npos) << msg;
  EXPECT_NE(msg.find("4 x 3 = 12"), std::string::npos) << msg;

  std::vector<float> nan_batch = BatchActions(spec, 4, 1);
  nan_batch[2 * 3 + 1] = std::numeric_limits<float>::quiet_NaN();
  msg = ThrownMessage([&] { pool.Step(nan_batch); });
  EXPECT_NE(msg.find("env 2"), std::string::npos) << msg;
  nan_batch[2 * 3 + 1] = std::numeric_limits<float>::infinity();
  msg = ThrownMessage([&] { pool.Step(nan_batch); });
  EXPECT_NE(msg.find("env 2"), std::string::npos) << msg;

  std::vector<float> two(2 * 3, 0.0f);
  msg = ThrownMessage([&] { pool.Send(two, std::vector<int>{1, 4}); });
  EXPECT_NE(msg.find("env id 4 out of range [0, 4)"), std::string::npos) << msg;
  msg = ThrownMessage([&] { pool.Send(two, std::vector<int>{-1, 0}); });
  EXPECT_NE(msg.find("-1"), std::string::npos) << msg;
  msg = ThrownMessage([&] { pool.Send(two, std::vector<int>{3, 3}); });
  EXPECT_NE(msg.find("env 3"), std::string::npos) << msg;
  msg = ThrownMessage([&] { pool.Send(two, std::vector<int>{0}); });
  EXPECT_NE(msg.find("1 x 3 = 3"), std::string::npos) << msg;
  std::vector<float> nan_two = two;
  nan_two[4] = std::numeric_limits<float>::quiet_NaN();
  msg = ThrownMessage([&] { pool.Send(nan_two, std::vector<int>{0, 3}); });
  EXPECT_NE(msg.find("env 3"), std::string::npos) << msg;

  EXPECT_EQ(PoolState(pool), before) << "a rejected call changed the pool";

  // After the rejections the ids are free: a valid Send and Recv work.
  pool.Send(two, std::vector<int>{0, 3});
  msg = ThrownMessage([&] { pool.Send(two, std::vector<int>{3, 1}); });
  EXPECT_NE(msg.find("env 3"), std::string::npos) << msg;
  EXPECT_THROW(pool.Step(BatchActions(spec, 4, 2)), std::logic_error);
  const Batch b = pool.Recv();
  EXPECT_EQ(std::set<int>(b.env_ids.begin(), b.env_ids.end()), (std::set<int>{0, 3}));
  EXPECT_THROW(pool.Recv(), std::logic_error) << "nothing pending";
  EXPECT_NO_THROW(pool.Step(BatchActions(spec, 4, 2)));
}

TEST(Pool, RejectsBadOptions) {
  EXPECT_THROW(Pool({.task = "Hopper-v4", .num_envs = 0}), std::invalid_argument);
  EXPECT_THROW(Pool({.task = "Hopper-v4", .num_envs = 2, .num_threads = 0}),
               std::invalid_argument);
  EXPECT_THROW(Pool({.task = "Hopper-v4", .num_envs = 2, .batch_size = 3}),
               std::invalid_argument);
  const std::string msg = ThrownMessage([] { Pool pool({.task = "hopper-v4"}); });
  EXPECT_NE(msg.find("Hopper-v4"), std::string::npos) << msg;
  Pool pool({.task = "Hopper-v4", .num_envs = 2});
  EXPECT_THROW(pool.Step(std::vector<float>(6, 0.0f)), std::logic_error) << "Reset first";
  EXPECT_THROW(pool.env(2), std::invalid_argument);
}

TEST(Pool, OutputsAreMappedInPlace) {
  Pool pool({.task = "Swimmer-v4", .num_envs = 4, .num_threads = 2, .seed = 1});
  const float* obs = pool.obs().data();
  const double* reward = pool.reward().data();
  pool.Reset();
  for (int k = 0; k < 5; ++k) pool.Step(BatchActions(pool.spec(), 4, k));
  EXPECT_EQ(pool.obs().data(), obs);
  EXPECT_EQ(pool.reward().data(), reward);
  EXPECT_EQ(pool.obs().size(), 4u * pool.spec().obs_size);
}

}  // namespace
}  // namespace bsac::vecenv
