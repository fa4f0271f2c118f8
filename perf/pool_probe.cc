#include "perf/pool_probe.h"

#include <mujoco/mujoco.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <thread>
#include <vector>

#include "vecenv/pool.h"
#include "vecenv/registry.h"

namespace bsac::perf {
namespace {

using vecenv::Env;
using vecenv::Pool;
using vecenv::Rng;
using vecenv::TaskSpec;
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

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

struct PoolProbe::Impl {
  Impl(const std::string& task, int num_envs, int num_threads)
      : task(task),
        num_envs(num_envs),
        pool({.task = task, .num_envs = num_envs, .num_threads = num_threads, .seed = kSeed}),
        bank(ActionBank(pool.spec(), num_envs)),
        single(std::min(num_envs, num_threads) == 1),
        num_threads(num_threads) {}
  std::string task;
  int num_envs;
  Pool pool;
  std::vector<std::vector<float>> bank;
  bool single;
  int num_threads;
  std::unique_ptr<RawReplay> raw, lockstep;
  long k = 0;
  double pool_seconds = 0, raw_seconds = 0, env_steps = 0;
  std::vector<double> ratios, lockstep_ratios;  // raw / pool time per round
};

PoolProbe::PoolProbe(const std::string& task, int num_envs, int num_threads)
    : impl_(std::make_unique<Impl>(task, num_envs, num_threads)) {}
PoolProbe::~PoolProbe() = default;
int PoolProbe::num_envs() const { return impl_->num_envs; }

std::string PoolProbe::Check() {
  Impl& s = *impl_;
  const TaskSpec& spec = s.pool.spec();
  s.pool.Reset();
  auto lone = vecenv::MakeEnv(s.task, kSeed, 0);
  std::vector<float> obs(spec.obs_size);
  lone->Reset(obs.data());
  lone->Step(s.bank[0].data(), obs.data());
  s.pool.Step(s.bank[0]);
  if (std::memcmp(obs.data(), s.pool.final_obs().data(), obs.size() * sizeof(float)) != 0) {
    return "pool env 0 differs from a lone Env with the same stream";
  }
  for (s.k = 1; s.k < 20; ++s.k) s.pool.Step(s.bank[s.k % kBankSize]);  // warm up
  s.raw = std::make_unique<RawReplay>(s.pool, s.num_threads, &s.bank, /*step_major=*/false);
  s.lockstep = std::make_unique<RawReplay>(s.pool, s.num_threads, &s.bank, /*step_major=*/true);
  return "";
}

void PoolProbe::Round(int steps, const std::function<void()>& pause,
                      const std::function<void()>& resume) {
  Impl& s = *impl_;
  const long k0 = s.k;
  const double cpu0 = ThreadCpuSeconds();
  const double wall0 = WallSeconds();
  for (int st = 0; st < steps; ++st) {
    s.pool.Step(s.bank[s.k++ % kBankSize]);
    for (int i = 0; i < s.num_envs; ++i) {
      if (s.pool.terminated()[i] || s.pool.truncated()[i]) {
        s.raw->RecordReset(i, st, s.pool.env(i));
        s.lockstep->RecordReset(i, st, s.pool.env(i));
      }
    }
  }
  const double p = s.single ? ThreadCpuSeconds() - cpu0 : WallSeconds() - wall0;
  if (pause) pause();
  const double r = s.raw->Run(steps, k0);
  const double l = s.lockstep->Run(steps, k0);
  if (resume) resume();
  s.pool_seconds += p;
  s.raw_seconds += r;
  s.env_steps += double{1} * steps * s.num_envs;
  if (s.ratios.size() < (1u << 16)) {
    s.ratios.push_back(r / p);
    s.lockstep_ratios.push_back(l / p);
  }
}

int PoolProbe::RoundSteps() {
  // Rounds of about 10 ms: short enough that load changes on a shared machine hit both sides
  // alike, long enough that starting the raw threads costs nothing measurable.
  Impl& s = *impl_;
  const double before = s.pool_seconds;
  Round(1);
  return std::max(1, static_cast<int>(0.01 / std::max(s.pool_seconds - before, 1e-9)));
}

void PoolProbe::RunFor(double seconds) {
  const int round = RoundSteps();
  const double start = impl_->pool_seconds;
  do {
    Round(round);
  } while (impl_->pool_seconds - start < seconds);
}

PoolRates PoolProbe::Rates(std::string* error) {
  Impl& s = *impl_;
  PoolRates r;
  if (error != nullptr) {
    *error = s.raw && s.raw->SameStateAs(s.pool) && s.lockstep->SameStateAs(s.pool)
                 ? ""
                 : "the raw replay did not simulate the pool's states";
  }
  r.env_steps = s.env_steps;
  r.pool_steps_per_s = s.env_steps / s.pool_seconds;
  r.raw_steps_per_s = s.env_steps / s.raw_seconds;
  r.raw_ratio = Median(s.ratios);
  r.lockstep_ratio = Median(s.lockstep_ratios);
  r.raw_ratio_total = s.raw_seconds / s.pool_seconds;
  r.divergences = s.pool.divergence_count();
  return r;
}

}  // namespace bsac::perf
