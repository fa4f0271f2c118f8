// The trainer's own state inside a checkpoint (CheckpointInfo::trainer_state): counters, the
// learner's last metrics, the current observations and every env's snapshot. One field list
// (Fields) serves writing and reading.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace bsac::engine {

struct TrainerState {
  int64_t step = 0;          // env steps done, all envs together
  int64_t episodes = 0;      // training episodes finished
  int64_t updates = 0;       // gradient updates done
  int64_t evals = 0;         // evaluations done
  double wall_seconds = 0;   // of every session of the run so far
  // The training loops' CPU time (user + system, every thread) of every session so far; NaN
  // when an earlier session's engine did not count it (states before version 4).
  double cpu_seconds = 0;
  double last_train_return = 0, last_eval_return = 0;
  std::vector<double> metrics;          // the learner's, by its MetricColumns
  std::vector<float> obs;               // [E x O]
  std::vector<std::string> snapshots;   // one per env
};

// 4: the CPU seconds after the snapshots. 3: the learner's metrics as one list. 1 to 3 are still
// read (1 and 2 held BSAC's statistics by name), their CPU seconds NaN.
inline constexpr uint32_t kTrainerStateVersion = 4;

std::string EncodeTrainerState(const TrainerState& state);
// `metric_columns`: the learner's column names, which map the statistics of versions 1 and 2.
// Throws std::runtime_error starting with `source` for a truncated or unknown state.
TrainerState DecodeTrainerState(const std::string& bytes,
                                const std::vector<std::string>& metric_columns,
                                const std::string& source);

}  // namespace bsac::engine
