// Whole BSAC/SAC updates: updates per second and achieved GFLOP/s, against the FMA peak of the
// same number of threads measured in the same run.
//
// Rows: {sac, every paper preset} on its task's sizes (Hopper O=11 A=3, Walker2d O=17 A=6,
// Humanoid O=376 A=17) x batch {256, 1024} x threads {1, 2}; hidden 2 x 256 everywhere.
// Counters: updates_per_s, GFLOPS (declared flops of one update / wall time), peak_frac
// (GFLOPS / the threads-thread FMA peak). The flop count is BsacLearner::UpdateFlopsPerSample
// (multiply-adds x 2 of every forward and backward pass) x batch.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "algo/bsac.h"
#include "kernels/fma_peak.h"
#include "kernels/gemm.h"
#include "kernels/rng.h"

namespace bsac::algo {
namespace {

struct Task {
  const char* name;
  int obs, act;
};

double g_peak[3] = {0, 0, 0};  // by thread count

void BM_Update(benchmark::State& state, const std::string& preset, Task task) {
  const int batch = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  BsacConfig config;
  config.seed = 1;
  BsacLearner learner(MakeBsnPreset(preset, task.act), task.obs, std::vector<float>(task.act, 1.0f),
                      config, threads);
  // A replay of random transitions; one fixed minibatch (sampling is not what is measured).
  ReplayBuffer replay(4096, task.obs, task.act, 1);
  std::vector<float> obs(task.obs), next(task.obs), act(task.act);
  for (int i = 0; i < 4096; ++i) {
    kernels::FillUniform(obs.data(), task.obs, -1, 1, 7, i);
    kernels::FillUniform(next.data(), task.obs, -1, 1, 8, i);
    kernels::FillUniform(act.data(), task.act, -1, 1, 9, i);
    const double reward = std::sin(0.01 * i);
    const uint8_t term = i % 200 == 199, trunc = 0;
    replay.Add(obs.data(), act.data(), &reward, &term, &trunc, next.data());
  }
  ReplayBatch b;
  replay.Sample(batch, 3, 0, b);
  // Verify before timing: a few updates stay finite.
  uint64_t index = 0;
  for (int i = 0; i < 3; ++i) {
    const UpdateStats s = learner.Update(b, index++);
    if (!std::isfinite(s.critic_loss) || !std::isfinite(s.actor_loss)) {
      state.SkipWithError("update produced a non-finite loss");
      return;
    }
  }
  for (auto _ : state) learner.Update(b, index++);
  const double flops = learner.UpdateFlopsPerSample() * batch;
  state.counters["updates_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                       benchmark::Counter::kIsRate);
  state.counters["GFLOPS"] = benchmark::Counter(flops * 1e-9 * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["peak_frac"] = benchmark::Counter(
      flops * 1e-9 * state.iterations() / g_peak[threads], benchmark::Counter::kIsRate);
  state.SetLabel(preset + " " + task.name + " " + kernels::BlasCoreName());
}

void RegisterAll() {
  const Task hopper{"Hopper", 11, 3}, walker{"Walker2d", 17, 6}, humanoid{"Humanoid", 376, 17};
  const std::vector<std::pair<std::string, Task>> rows = {
      {"sac", hopper},   {"hopper-3p", hopper},     {"sac", walker},
      {"walker2d-5p", walker}, {"sac", humanoid}, {"humanoid-3p", humanoid},
      {"humanoid-5p", humanoid}, {"humanoid-9p", humanoid}};
  for (const auto& [preset, task] : rows) {
    benchmark::RegisterBenchmark(("Update/" + preset + "/" + task.name).c_str(), BM_Update, preset, task)
        ->ArgsProduct({{256, 1024}, {1, 2}})
        ->ArgNames({"batch", "threads"})
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace
}  // namespace bsac::algo

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  bsac::algo::g_peak[1] = bsac::kernels::MeasureFmaPeakGflops(1);
  bsac::algo::g_peak[2] = bsac::kernels::MeasureFmaPeakGflops(2);
  benchmark::AddCustomContext("fma_peak_gflops_1_thread", std::to_string(bsac::algo::g_peak[1]));
  benchmark::AddCustomContext("fma_peak_gflops_2_threads", std::to_string(bsac::algo::g_peak[2]));
  benchmark::AddCustomContext("blas_core", bsac::kernels::BlasCoreName());
  bsac::algo::RegisterAll();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
