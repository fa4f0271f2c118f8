// `bsac bench`: the throughput benchmark of a machine in one command. It runs the measurement
// cores of perf/ (the ones the Google Benchmark targets use) and the real trainer:
//   FMA peak (1 and T threads) -> pool env steps/s against the raw MuJoCo loop -> updates/s,
//   GFLOP/s and fraction of the FMA peak for SAC and each preset -> actor latency at batch 1 ->
//   end-to-end training rate (Hopper-v2, hopper-3p) -> PPO end to end with 1, 8 and 32 envs
//   against the raw MuJoCo loop of the same task and threads -> a table on `out`, and the same figures
//   in a JSON and a CSV file, each labelled with the machine (CPU model, cores) and the build.
#pragma once

#include <ostream>
#include <string>

namespace bsac::engine {

struct BenchOptions {
  bool quick = false;            // Hopper rows only and shorter measurements (about 10 s)
  double seconds = 0;            // per measured row; 0: 1.0 (0.25 with quick)
  int threads = 0;               // T of the multi-threaded rows; 0: all cores
  int64_t e2e_steps = 0;         // learning steps of the end-to-end row; 0: 3000 (400 quick)
  std::string json = "bsac-bench.json";
  std::string csv = "bsac-bench.csv";
};

// Returns the exit code; errors (an unwritable output file, a failed check) go to `err`.
int RunBench(const BenchOptions& options, std::ostream& out, std::ostream& err);

}  // namespace bsac::engine
