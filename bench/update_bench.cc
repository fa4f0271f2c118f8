// Whole BSAC/SAC updates: updates per second and achieved GFLOP/s, against the FMA peak of the
// same number of threads measured in the same run.
//
// Rows: {sac, every paper preset} on its task's sizes (Hopper O=11 A=3, Walker2d O=17 A=6,
// Humanoid O=376 A=17) x batch {256, 1024} x threads {1, 2}; hidden 2 x 256 everywhere; the
// V-network variant (UpdateV/) for the paper's presets at batch 256; and Act/: the whole actor
// at batch 1; CrossCoreRead/: reading bytes another CPU has just written against bytes this
// one wrote; UpdateShard/: one thread with other shard sizes than the default (128 at batch
// 256, 256 at 1024: BsacLearner::AutoShardSize), what the fixed shards cost at one thread. The measurement cores are
// perf/update_probe.h.
// Counters: updates_per_s, GFLOPS (declared flops of one update / wall time), peak_frac
// (GFLOPS / the threads-thread FMA peak). The flop count is BsacLearner::UpdateFlopsPerSample
// (multiply-adds x 2 of every forward and backward pass) x batch. Act/ rows: weight_stream_us
// (the floor: the actor's weights read once on one thread), floor_ratio (the timed loop over
// that floor) and paired_ratio (the same ratio from interleaved pairs, ActProbe::FloorRatio).
// Two-thread Update rows also report machine_scaling: what the bare FMA loop gained from a
// second thread in wall time just before and just after the row (the lower of the two). A
// reading well under 2 says the machine, not the update, lacked the second core then (a shared
// host can take a VM's vCPU away for seconds without the guest seeing steal time). And
// core_to_core_ns: the round trip of a cache line between the two CPUs (the higher of the two
// readings), which a host can change by placing the vCPUs on cores further apart; the update's
// two-thread gain falls with it while the FMA loop's does not (bench/README.md).
#include <benchmark/benchmark.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "algo/shard_arena.h"
#include "perf/update_probe.h"
#include "kernels/fma_peak.h"
#include "kernels/isa.h"
#include "kernels/gemm.h"

namespace bsac::perf {
namespace {

struct Task {
  const char* name;
  int obs, act;
};

double g_peak[3] = {0, 0, 0};  // by thread count

// Pins the calling thread to one CPU (sched_setaffinity of thread 0 = the caller).
bool PinTo(int cpu) {
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  return sched_setaffinity(0, sizeof(one), &one) == 0;
}

// The first two CPUs this process may run on (fewer when it has fewer), and the whole set in
// `allowed` for restoring the affinity afterwards.
std::vector<int> FirstTwoCpus(cpu_set_t& allowed) {
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof(allowed), &allowed) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE && cpus.size() < 2; ++c) {
    if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
  }
  return cpus;
}

struct MachineProbe {
  double scaling = 0;        // wall-clock speed-up of the FMA loop on two threads over one
  double round_trip_ns = 0;  // a cache line's round trip between the two CPUs
};

// The median of 5 interleaved FMA pairs and of 5 ping-pong bursts (about 0.15 s in all), each
// thread pinned to its own CPU. Wall time, not CPU time: a vCPU the host has descheduled still
// accrues CPU time in the guest. Pinned: a new thread on a busy machine can share its parent's
// core for tens of milliseconds before the load balancer moves it, which would read as a
// missing core. Zeros when fewer than 2 CPUs are ours.
MachineProbe ProbeMachine() {
  cpu_set_t allowed;
  const std::vector<int> cpus = FirstTwoCpus(allowed);
  if (cpus.size() < 2 || !PinTo(cpus[0])) return {};
  using Clock = std::chrono::steady_clock;
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  constexpr int64_t kIterations = int64_t{1} << 22;
  constexpr int kRoundTrips = 20000;
  std::vector<double> ratios, trips;
  for (int pair = 0; pair < 5; ++pair) {
    auto start = Clock::now();
    kernels::FmaChains(kIterations);
    const double one = std::chrono::duration<double>(Clock::now() - start).count();
    // The ball: odd values are the main thread's serves, even ones the other's returns.
    alignas(64) std::atomic<int> ball{0};
    std::thread other([&ball, cpu = cpus[1]] {
      PinTo(cpu);
      for (int i = 0; i < kRoundTrips; ++i) {
        while (ball.load(std::memory_order_acquire) != 2 * i + 1) {
        }
        ball.store(2 * i + 2, std::memory_order_release);
      }
      while (ball.load(std::memory_order_acquire) != -1) {  // the main thread saw the last
      }
      kernels::FmaChains(kIterations);
    });
    start = Clock::now();
    for (int i = 0; i < kRoundTrips; ++i) {
      ball.store(2 * i + 1, std::memory_order_release);
      while (ball.load(std::memory_order_acquire) != 2 * i + 2) {
      }
    }
    trips.push_back(std::chrono::duration<double>(Clock::now() - start).count() * 1e9 / kRoundTrips);
    ball.store(-1, std::memory_order_release);  // both start the FMA loop
    start = Clock::now();
    kernels::FmaChains(kIterations);
    other.join();
    ratios.push_back(2.0 * one / std::chrono::duration<double>(Clock::now() - start).count());
  }
  sched_setaffinity(0, sizeof(allowed), &allowed);
  return {median(ratios), median(trips)};
}

// Arguments batch, threads; shard: the learner's shard size (0: its default).
void UpdateRow(benchmark::State& state, const std::string& preset, Task task,
               const std::string& variant, int shard) {
  const int batch = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  UpdateProbe probe(preset, task.obs, task.act, batch, threads, variant, shard);
  if (const std::string error = probe.Check(); !error.empty()) {
    state.SkipWithError(error.c_str());
    return;
  }
  const MachineProbe before = threads == 2 ? ProbeMachine() : MachineProbe{};
  for (auto _ : state) probe.Update();
  if (threads == 2) {
    // The probe's pool may spin a little after its last task; let it sleep first.
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const MachineProbe after = ProbeMachine();
    if (before.scaling > 0 && after.scaling > 0) {  // not on a machine of one CPU
      state.counters["machine_scaling"] = std::min(before.scaling, after.scaling);
      state.counters["core_to_core_ns"] = std::max(before.round_trip_ns, after.round_trip_ns);
    }
  }
  const double flops = probe.FlopsPerUpdate();
  state.counters["updates_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                       benchmark::Counter::kIsRate);
  state.counters["GFLOPS"] = benchmark::Counter(flops * 1e-9 * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["peak_frac"] = benchmark::Counter(
      flops * 1e-9 * state.iterations() / g_peak[threads], benchmark::Counter::kIsRate);
  state.SetLabel(preset + " " + task.name + " " + variant + " " + kernels::BlasCoreName());
}

void BM_Update(benchmark::State& state, const std::string& preset, Task task,
               const std::string& variant) {
  UpdateRow(state, preset, task, variant, 0);
}

// Arguments batch, threads, shard.
void BM_UpdateShard(benchmark::State& state, const std::string& preset, Task task) {
  UpdateRow(state, preset, task, "target-q", static_cast<int>(state.range(2)));
}

// The whole actor at batch 1 through BsacLearner::Act (deterministic): acting for one env on
// BM_Update with the trainer's adaptive arena (algo/shard_arena.h), its period shortened so
// that it settles within a benchmark's run: on a busy machine it should keep the better of the
// 1-thread and 2-thread rows (bench/busy_machine.sh).
void BM_UpdateAdaptive(benchmark::State& state, const std::string& preset, Task task) {
  algo::ShardArena::SetAdaptiveDefault(true, 1024, 128);
  BM_Update(state, preset, task, "target-q");
  algo::ShardArena::SetAdaptiveDefault(false);
}

// an observation of `env` under way (ActProbe), on a learner of 1 or 2 threads.
void BM_Act(benchmark::State& state, const std::string& preset, const std::string& env) {
  ActProbe probe(preset, env, static_cast<int>(state.range(0)));
  for (int i = 0; i < 20; ++i) probe.Act();
  for (auto _ : state) probe.Act();
  // The floor (reading the weights once on one thread), measured after the timed loop;
  // floor_ratio is the timed loop's mean over it, paired_ratio the median of interleaved pairs
  // (ActProbe::FloorRatio), which the machine's drift between the two measurements leaves.
  const double floor = probe.WeightStreamMicroseconds(0.2);
  state.counters["weight_stream_us"] = floor;
  state.counters["floor_ratio"] = benchmark::Counter(
      1e-6 * floor * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["paired_ratio"] = probe.FloorRatio(0.3);
  state.SetLabel(preset + " " + env);
}

// Reading `bytes` that another CPU has just written (cross:1) or that this one has (cross:0):
// what a two-thread update pays to move gradients and weights between its cores. The writer is
// pinned to the second CPU and the reader to the first (as ProbeMachine); only the read is
// timed. Counters: us_per_mb, and core_to_core_ns at the time.
void BM_CrossCoreRead(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0)) / sizeof(float);
  const bool cross = state.range(1) != 0;
  cpu_set_t allowed;
  const std::vector<int> cpus = FirstTwoCpus(allowed);
  if (cpus.size() < 2) {
    state.SkipWithError("needs two CPUs");
    return;
  }
  const double round_trip = ProbeMachine().round_trip_ns;
  std::vector<float> buffer(n, 1.0f);
  std::atomic<int> turn{0};  // odd: the writer's turn; even: the reader's; -1: stop
  std::thread writer([&] {
    PinTo(cpus[1]);
    for (int k = 1;; k += 2) {
      int t;
      while ((t = turn.load(std::memory_order_acquire)) != k && t != -1) {
      }
      if (t == -1) return;
      for (size_t i = 0; i < n; ++i) buffer[i] += 1.0f;
      turn.store(k + 1, std::memory_order_release);
    }
  });
  PinTo(cpus[0]);
  float sink = 0;
  int k = 1;
  for (auto _ : state) {
    if (cross) {
      turn.store(k, std::memory_order_release);
      while (turn.load(std::memory_order_acquire) != k + 1) {
      }
      k += 2;
    } else {
      for (size_t i = 0; i < n; ++i) buffer[i] += 1.0f;
    }
    const auto start = std::chrono::steady_clock::now();
    sink += kernels::StreamSum(buffer.data(), static_cast<int64_t>(n));
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  turn.store(-1, std::memory_order_release);
  writer.join();
  sched_setaffinity(0, sizeof(allowed), &allowed);
  benchmark::DoNotOptimize(sink);
  // Time / value, with value = MB read x 1e-6: microseconds per MB.
  state.counters["us_per_mb"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(state.range(0)) * 1e-12,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["core_to_core_ns"] = round_trip;
}

void RegisterAll() {
  const Task hopper{"Hopper", 11, 3}, walker{"Walker2d", 17, 6}, humanoid{"Humanoid", 376, 17};
  const std::vector<std::pair<std::string, Task>> rows = {
      {"sac", hopper},   {"hopper-3p", hopper},     {"sac", walker},
      {"walker2d-5p", walker}, {"sac", humanoid}, {"humanoid-3p", humanoid},
      {"humanoid-5p", humanoid}, {"humanoid-9p", humanoid}};
  for (const Task& task : {hopper, walker, humanoid}) {
    for (const char* algo : {"td3", "ddpg"}) {
      benchmark::RegisterBenchmark(("Update" + std::string(algo == std::string("td3") ? "TD3" : "DDPG") +
                                    "/sac/" + task.name).c_str(),
                                   BM_Update, "sac", task, algo)
          ->ArgsProduct({{256, 1024}, {1, 2}})
          ->ArgNames({"batch", "threads"})
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
    }
  }
  for (const auto& [preset, task] : rows) {
    benchmark::RegisterBenchmark(("Update/" + preset + "/" + task.name).c_str(), BM_Update, preset,
                                 task, "target-q")
        ->ArgsProduct({{256, 1024}, {1, 2}})
        ->ArgNames({"batch", "threads"})
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  }
  for (const auto& [preset, task] : {rows[0], rows[1], rows[2], rows[3]}) {
    benchmark::RegisterBenchmark(("UpdateAdaptive/" + preset + "/" + task.name).c_str(),
                                 BM_UpdateAdaptive, preset, task)
        ->ArgsProduct({{256}, {2}})
        ->ArgNames({"batch", "threads"})
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  }
  for (const auto& [preset, task] : {rows[0], rows[1], rows[2], rows[3], rows[6]}) {
    benchmark::RegisterBenchmark(("UpdateShard/" + preset + "/" + task.name).c_str(),
                                 BM_UpdateShard, preset, task)
        ->Args({256, 1, 128})
        ->Args({256, 1, 256})
        ->Args({1024, 1, 128})
        ->Args({1024, 1, 256})
        ->Args({1024, 1, 512})
        ->ArgNames({"batch", "threads", "shard"})
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  }
  // The paper's V-network variant on the paper's three tasks.
  for (const auto& [preset, task] : {rows[1], rows[3], rows[6]}) {
    benchmark::RegisterBenchmark(("UpdateV/" + preset + "/" + task.name).c_str(), BM_Update,
                                 preset, task, "v-network")
        ->ArgsProduct({{256}, {1, 2}})
        ->ArgNames({"batch", "threads"})
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("CrossCoreRead", BM_CrossCoreRead)
      ->ArgsProduct({{1 << 18, 1 << 20, 1 << 22}, {0, 1}})
      ->ArgNames({"bytes", "cross"})
      ->UseManualTime()
      ->Unit(benchmark::kMicrosecond);
  // Humanoid-v3's observations end in 84 zeros (contact forces, not computed by v2/v3), whose
  // weights the batch-1 product skips; v4 fills them, and its row reads every weight.
  std::vector<std::pair<std::string, std::string>> actors;
  for (const auto& [preset, task] : rows) actors.emplace_back(preset, std::string(task.name) + "-v3");
  actors.emplace_back("humanoid-5p", "Humanoid-v4");
  for (const auto& [preset, env] : actors) {
    benchmark::RegisterBenchmark(("Act/" + preset + "/" + env + "/batch:1").c_str(), BM_Act,
                                 preset, env)
        ->Arg(1)
        ->Arg(2)
        ->ArgName("threads")
        ->UseRealTime()
        ->Unit(benchmark::kMicrosecond);
  }
}

}  // namespace
}  // namespace bsac::perf

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  bsac::perf::g_peak[1] = bsac::kernels::MeasureFmaPeakGflops(1);
  bsac::perf::g_peak[2] = bsac::kernels::MeasureFmaPeakGflops(2);
  benchmark::AddCustomContext("fma_peak_gflops_1_thread", std::to_string(bsac::perf::g_peak[1]));
  benchmark::AddCustomContext("fma_peak_gflops_2_threads", std::to_string(bsac::perf::g_peak[2]));
  benchmark::AddCustomContext("blas_core", bsac::kernels::BlasCoreName());
  benchmark::AddCustomContext("isa", bsac::kernels::IsaDescription());
  bsac::perf::RegisterAll();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
