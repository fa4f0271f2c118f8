// Env steps per second of the vectorised pool against the raw MuJoCo loop (the machine's limit).
//
// Unit: env steps (one env step = frame_skip mj_step calls). Benchmark Pool/<task>/E:<E>/T:<T>
// times Pool::Step (E envs, T threads, random actions from a bank, autoreset included). Between
// its timed rounds (timing paused) the raw loop replays the same round: E mjData copied from the
// pool's envs at the start, T plain std::threads each stepping its share, ctrl = the same
// actions, frame_skip x mj_step, and mj_resetData + the same reset state + mj_forward where the
// pool's episodes ended -- no pool, no observations, no rewards, no checks, no synchronisation
// between steps. Both sides thus simulate bit-identical states, and load from other processes on
// a shared machine hits both alike.
// The raw loop runs each env through the whole round before the next (one mjData hot in cache,
// the machine's limit); a second replay, "lockstep", steps all envs once per step as the pool
// must, and so separates the pool's own cost from the cache cost of stepping E envs in lockstep.
// Counters: env_steps_per_s (pool), raw_env_steps_per_s, raw_ratio = pool rate / raw rate as the
// median over rounds of about 10 ms (raw_ratio_total: over all rounds), lockstep_ratio = pool
// rate / lockstep rate (median). Rates are in wall time,
// or in the calling thread's CPU time when min(E, T) = 1 (that thread then does all the work, and
// CPU time does not count time slices lost to other processes). The benchmark's own Time column
// includes the pool's checks of the flags for the replay; the counters are the figures.
// Before timing, env 0 of the pool is checked against a lone Env with the same stream.
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "vecenv/pool.h"
#include "vecenv/registry.h"

namespace {

using bsac::vecenv::Env;
using bsac::vecenv::Pool;
using bsac::vecenv::Rng;
using bsac::vecenv::TaskSpec;
using Clock = std::chrono::steady_clock;

constexpr int kBankSize = 16;  // distinct random action batches, cycled
constexpr std::uint64_t kSeed = 1;

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double WallSeconds() {
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

// kBankSize batches of [E x A] actions uniform in the control range.
std::vector<std::vector<float>> ActionBank(const TaskSpec& spec, int num_envs) {
  Rng rng(kSeed + 77);
  std::vector<std::vector<float>> bank(kBankSize);
  for (auto& batch : bank) {
    for (int i = 0; i < num_envs; ++i) {
      for (int j = 0; j < spec.action_size; ++j) {
        batch.push_back(static_cast<float>(rng.Uniform(spec.action_low[j], spec.action_high[j])));
      }
    }
  }
  return bank;
}

// The raw loop: replays a pool round on its own mjData.
class RawReplay {
 public:
  // step_major: each thread steps all its envs once per step, as the pool does (the envs'
  // data stay in cache only if they all fit); else each thread runs one env through the whole
  // round before the next (one mjData hot in cache: the machine's limit).
  RawReplay(Pool& pool, int num_threads, const std::vector<std::vector<float>>* bank,
            bool step_major)
      : step_major_(step_major),
        m_(pool.env(0).model()),
        spec_(pool.spec()),
        bank_(bank),
        num_envs_(pool.num_envs()),
        num_threads_(std::min(num_threads, pool.num_envs())),
        resets_(pool.num_envs()) {
    for (int i = 0; i < num_envs_; ++i) {
      data_.push_back(mj_makeData(m_));
      mj_copyData(data_.back(), m_, pool.env(i).data());
    }
  }
  ~RawReplay() {
    for (mjData* d : data_) mj_deleteData(d);
  }
  RawReplay(const RawReplay&) = delete;
  RawReplay& operator=(const RawReplay&) = delete;

  // Whether the replay ended in the pool's states, bit for bit.
  bool SameStateAs(Pool& pool) const {
    for (int i = 0; i < num_envs_; ++i) {
      const mjData* p = pool.env(i).data();
      if (std::memcmp(p->qpos, data_[i]->qpos, sizeof(mjtNum) * spec_.nq) != 0 ||
          std::memcmp(p->qvel, data_[i]->qvel, sizeof(mjtNum) * spec_.nv) != 0) {
        return false;
      }
    }
    return true;
  }

  // Records, during a pool round, that env i's episode ended at step `step` of the round.
  void RecordReset(int i, int step, const Env& env) {
    Reset r{step, std::vector<double>(spec_.nq + spec_.nv)};
    env.GetResetState(r.state.data(), r.state.data() + spec_.nq);
    resets_[i].push_back(std::move(r));
  }
  // Replays `steps` steps starting at action index k0; returns seconds (see the header).
  double Run(int steps, long k0) {
    const double cpu0 = ThreadCpuSeconds();
    const double wall0 = WallSeconds();
    std::vector<std::thread> threads;
    for (int t = 1; t < num_threads_; ++t) threads.emplace_back(&RawReplay::Work, this, t, steps, k0);
    Work(0, steps, k0);
    for (auto& th : threads) th.join();
    const double seconds = num_threads_ == 1 ? ThreadCpuSeconds() - cpu0 : WallSeconds() - wall0;
    for (auto& r : resets_) r.clear();
    std::fill(next_.begin(), next_.end(), 0);
    return seconds;
  }

 private:
  struct Reset {
    int step;
    std::vector<double> state;  // qpos, qvel
  };
  // Thread t steps envs t, t + T, ...
  void Work(int t, int steps, long k0) {
    if (step_major_) {
      for (int s = 0; s < steps; ++s) {
        for (int i = t; i < num_envs_; i += num_threads_) StepOne(i, s, k0);
      }
    } else {
      for (int i = t; i < num_envs_; i += num_threads_) {
        for (int s = 0; s < steps; ++s) StepOne(i, s, k0);
      }
    }
  }
  void StepOne(int i, int s, long k0) {
    const int a = spec_.action_size;
    mjData* d = data_[i];
    const float* actions = (*bank_)[(k0 + s) % kBankSize].data() + i * a;
    for (int j = 0; j < a; ++j) d->ctrl[j] = actions[j];
    for (int f = 0; f < spec_.frame_skip; ++f) mj_step(m_, d);
    std::size_t& next = next_[i];
    if (next < resets_[i].size() && resets_[i][next].step == s) {
      mj_resetData(m_, d);
      mju_copy(d->qpos, resets_[i][next].state.data(), spec_.nq);
      mju_copy(d->qvel, resets_[i][next].state.data() + spec_.nq, spec_.nv);
      mj_forward(m_, d);
      ++next;
    }
  }

  bool step_major_;
  const mjModel* m_;
  TaskSpec spec_;
  const std::vector<std::vector<float>>* bank_;
  int num_envs_, num_threads_;
  std::vector<std::vector<Reset>> resets_;  // [E], this round's resets
  std::vector<std::size_t> next_ = std::vector<std::size_t>(num_envs_, 0);  // [E] into resets_
  std::vector<mjData*> data_;
};

void BM_Pool(benchmark::State& state, const std::string& task, int num_envs, int num_threads) {
  Pool pool({.task = task, .num_envs = num_envs, .num_threads = num_threads, .seed = kSeed});
  const TaskSpec& spec = pool.spec();
  const auto bank = ActionBank(spec, num_envs);
  // Check env 0 against a lone Env with its stream before timing.
  pool.Reset();
  auto lone = bsac::vecenv::MakeEnv(task, kSeed, 0);
  std::vector<float> obs(spec.obs_size);
  lone->Reset(obs.data());
  lone->Step(bank[0].data(), obs.data());
  pool.Step(bank[0]);
  if (std::memcmp(obs.data(), pool.final_obs().data(), obs.size() * sizeof(float)) != 0) {
    state.SkipWithError("pool env 0 differs from a lone Env with the same stream");
    return;
  }
  long k = 1;
  for (; k < 20; ++k) pool.Step(bank[k % kBankSize]);  // warm up
  RawReplay raw(pool, num_threads, &bank, /*step_major=*/false);
  RawReplay lockstep(pool, num_threads, &bank, /*step_major=*/true);
  const bool single = std::min(num_envs, num_threads) == 1;
  // One round: `steps` pool steps, then (timing paused) their replay on the raw loop.
  double pool_seconds = 0, raw_seconds = 0;
  std::vector<double> ratios, lockstep_ratios;  // raw / pool time per round
  ratios.reserve(1 << 16);
  lockstep_ratios.reserve(1 << 16);
  auto round_trip = [&](int steps, benchmark::State* timed) {
    const long k0 = k;
    const double cpu0 = ThreadCpuSeconds();
    const double wall0 = WallSeconds();
    for (int s = 0; s < steps; ++s) {
      pool.Step(bank[k++ % kBankSize]);
      for (int i = 0; i < num_envs; ++i) {
        if (pool.terminated()[i] || pool.truncated()[i]) {
          raw.RecordReset(i, s, pool.env(i));
          lockstep.RecordReset(i, s, pool.env(i));
        }
      }
    }
    const double p = single ? ThreadCpuSeconds() - cpu0 : WallSeconds() - wall0;
    if (timed != nullptr) timed->PauseTiming();
    const double r = raw.Run(steps, k0);
    const double l = lockstep.Run(steps, k0);
    if (timed != nullptr) timed->ResumeTiming();
    return std::make_tuple(p, r, l);
  };
  // Rounds of about 10 ms: short enough that load changes on a shared machine hit both sides
  // alike, long enough that starting the raw threads costs nothing measurable.
  const double p1 = std::get<0>(round_trip(1, nullptr));
  const int round = std::max(1, static_cast<int>(0.01 / std::max(p1, 1e-9)));
  while (state.KeepRunningBatch(round)) {
    const auto [p, r, l] = round_trip(round, &state);
    pool_seconds += p;
    raw_seconds += r;
    if (ratios.size() < ratios.capacity()) {
      ratios.push_back(r / p);
      lockstep_ratios.push_back(l / p);
    }
  }
  if (!raw.SameStateAs(pool) || !lockstep.SameStateAs(pool)) {
    state.SkipWithError("the raw replay did not simulate the pool's states");
    return;
  }
  const double steps = static_cast<double>(state.iterations()) * num_envs;
  state.SetItemsProcessed(static_cast<std::int64_t>(steps));
  state.counters["env_steps_per_s"] = steps / pool_seconds;
  state.counters["raw_env_steps_per_s"] = steps / raw_seconds;
  // The median over rounds: a burst of other load in one round does not move it.
  auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  state.counters["raw_ratio"] = median(ratios);
  state.counters["lockstep_ratio"] = median(lockstep_ratios);
  state.counters["raw_ratio_total"] = raw_seconds / pool_seconds;  // same steps on both sides
  state.counters["divergences"] = static_cast<double>(pool.divergence_count());
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const std::vector<std::string> tasks = {
      "Hopper-v2",  "Walker2d-v2", "Humanoid-v2", "Hopper-v4",           "Walker2d-v4",
      "Humanoid-v4", "HalfCheetah-v4", "Ant-v4", "Swimmer-v4",           "Reacher-v4",
      "InvertedPendulum-v4", "InvertedDoublePendulum-v4"};
  for (const std::string& task : tasks) {
    for (int e : {1, 4, 16, 64}) {
      for (int t : {1, 2}) {
        const std::string name =
            "Pool/" + task + "/E:" + std::to_string(e) + "/T:" + std::to_string(t);
        benchmark::RegisterBenchmark(name.c_str(), BM_Pool, task, e, t)
            ->UseRealTime()
            ->Unit(benchmark::kMicrosecond);
      }
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
