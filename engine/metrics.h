// The run's metrics.csv: one row per finished training episode and one per evaluation, flushed
// as written, so that a crash loses nothing written before it.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace bsac::engine {

// A file of the run folder could not be written (disk full, file-size limit, folder not
// writable): the trainer stops with its last checkpoint intact.
class WriteFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct MetricsRow {
  std::string kind;            // "train" or "eval"
  long long step = 0;          // env steps done
  double wall_seconds = 0;     // since the run (first start) began
  long long episode = 0;       // training episodes finished
  double value = 0;            // train: the episode's return; eval: mean return
  double length = 0;           // train: episode length; eval: mean length
  double eval_std = 0, eval_min = 0, eval_max = 0;
  std::vector<double> learner; // the learner's metrics of its last update, one per column
  double updates_per_second = 0, env_steps_per_second = 0;
  double cpu_seconds = NAN;    // the training loops' CPU time since the run began (NaN: unknown)
};

class MetricsFile {
 public:
  // Opens `path` for appending (writing the header when the file is new or empty): the fixed
  // columns, then `learner_columns` (algo::Learner::MetricColumns), then the two rates and,
  // with `cpu_known`, cpu_seconds. A file whose header ends without cpu_seconds (an engine
  // before it began the run) goes on without it, and so does a new file of a run whose CPU time
  // is unknown (resumed from an older engine's checkpoint). Throws WriteFailure when it cannot
  // be opened.
  MetricsFile(const std::string& path, const std::vector<std::string>& learner_columns,
              bool cpu_known = true);
  ~MetricsFile();
  MetricsFile(const MetricsFile&) = delete;
  MetricsFile& operator=(const MetricsFile&) = delete;
  // Throws WriteFailure when the row cannot be written.
  void Write(const MetricsRow& row);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  size_t columns_ = 0;
  bool cpu_column_ = true;
};

// Drops the rows after env step `step` (those a resumed run writes again) and a torn last line,
// atomically and durably (io::CommitRename); a missing file is left missing, a file with nothing
// to drop untouched. Throws WriteFailure when the rewrite cannot be written.
void TruncateMetricsAfter(const std::string& path, int64_t step);

// A metrics.csv row's first five columns, and its cpu_seconds (NaN in files without the column).
struct MetricRow {
  std::string kind;
  double step = 0, wall = 0, episode = 0, value = 0;
  double cpu = NAN;
};
// The rows of a metrics file as the run's history: lines cut by a crash are skipped, and rows
// that a resume wrote again replace the earlier ones from the same step on (files of binaries
// before resumes truncated the file hold the old session's rows after the checkpoint's step; a
// repeat is a row at an earlier step, or at the same step of the same kind and episode count).
// A last line without its newline, or a row short of the header's cpu_seconds, was cut by a
// crash and is skipped; files without the column read NaN there.
// Throws std::runtime_error naming the file when it cannot be read or lacks the header.
std::vector<MetricRow> ReadMetricRows(const std::string& path);

// A run's recent pace from its rows (ReadMetricRows): env steps per wall second from the first
// row at or before `window` env steps before the last to the last (all rows if they span less).
// NaN where that stretch covers no steps or no wall time (fewer than two rows).
double RecentStepRate(const std::vector<MetricRow>& rows, double window);

// Parsed columns of a metrics.csv, for plots: rows of one kind, as (step, value).
struct Curve {
  std::vector<double> step, value;
};
// Reads the "eval" and "train" rows of a metrics file; throws std::runtime_error naming the file
// when it cannot be read or lacks the expected header.
void ReadMetrics(const std::string& path, Curve* eval, Curve* train);

}  // namespace bsac::engine
