// The run's metrics.csv: one row per finished training episode and one per evaluation, flushed
// as written, so that a crash loses nothing written before it.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace bsac::engine {

struct MetricsRow {
  std::string kind;            // "train" or "eval"
  long long step = 0;          // env steps done
  double wall_seconds = 0;     // since the run (first start) began
  long long episode = 0;       // training episodes finished
  double value = 0;            // train: the episode's return; eval: mean return
  double length = 0;           // train: episode length; eval: mean length
  double eval_std = 0, eval_min = 0, eval_max = 0;
  double critic_loss = 0, actor_loss = 0, alpha_loss = 0, mean_q = 0;
  double value_loss = 0;       // the V-network variant's L_V
  std::vector<double> alpha;   // one, or one per node
  std::vector<double> entropy; // per node
  double updates_per_second = 0, env_steps_per_second = 0;
};

class MetricsFile {
 public:
  // Opens `path` for appending (writing the header when the file is new or empty). Column names
  // of the temperatures and node entropies come from `node_names`; with_value_loss adds the
  // column value_loss after mean_q (the V-network variant).
  MetricsFile(const std::string& path, const std::vector<std::string>& node_names,
              int temperatures, bool with_value_loss = false);
  ~MetricsFile();
  MetricsFile(const MetricsFile&) = delete;
  MetricsFile& operator=(const MetricsFile&) = delete;
  void Write(const MetricsRow& row);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  int nodes_ = 0, temperatures_ = 0;
  bool with_value_loss_ = false;
};

// Parsed columns of a metrics.csv, for plots: rows of one kind, as (step, value).
struct Curve {
  std::vector<double> step, value;
};
// Reads the "eval" and "train" rows of a metrics file; throws std::runtime_error naming the file
// when it cannot be read or lacks the expected header.
void ReadMetrics(const std::string& path, Curve* eval, Curve* train);

}  // namespace bsac::engine
