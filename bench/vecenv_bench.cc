// Env steps per second of the vectorised pool against the raw MuJoCo loop (the machine's limit).
//
// Unit: env steps (one env step = frame_skip mj_step calls). Benchmark Pool/<task>/E:<E>/T:<T>
// runs rounds of perf/pool_probe.h (the pool's steps timed, their replay on the raw loop
// with timing paused); the header there says what the raw and lockstep loops do.
// Counters: env_steps_per_s (pool), raw_env_steps_per_s, raw_ratio = pool rate / raw rate as the
// median over rounds of about 10 ms (raw_ratio_total: over all rounds), lockstep_ratio = pool
// rate / lockstep rate (median). The benchmark's own Time column includes the pool's checks of
// the flags for the replay; the counters are the figures. Before timing, env 0 of the pool is
// checked against a lone Env with the same stream.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "perf/pool_probe.h"

namespace {

void BM_Pool(benchmark::State& state, const std::string& task, int num_envs, int num_threads) {
  bsac::perf::PoolProbe probe(task, num_envs, num_threads);
  if (const std::string error = probe.Check(); !error.empty()) {
    state.SkipWithError(error.c_str());
    return;
  }
  const int round = probe.RoundSteps();
  while (state.KeepRunningBatch(round)) {
    probe.Round(round, [&] { state.PauseTiming(); }, [&] { state.ResumeTiming(); });
  }
  std::string error;
  const bsac::perf::PoolRates r = probe.Rates(&error);
  if (!error.empty()) {
    state.SkipWithError(error.c_str());
    return;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(r.env_steps));
  state.counters["env_steps_per_s"] = r.pool_steps_per_s;
  state.counters["raw_env_steps_per_s"] = r.raw_steps_per_s;
  state.counters["raw_ratio"] = r.raw_ratio;
  state.counters["lockstep_ratio"] = r.lockstep_ratio;
  state.counters["raw_ratio_total"] = r.raw_ratio_total;
  state.counters["divergences"] = static_cast<double>(r.divergences);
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
