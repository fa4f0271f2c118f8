#include "engine/metrics.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>

#include "io/h5_file.h"

namespace bsac::engine {
namespace {
constexpr const char* kFixedHeader =
    "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max";
constexpr const char* kCpuColumn = "cpu_seconds";

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::vector<std::string> SplitCommas(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream s(line);
  std::string f;
  while (std::getline(s, f, ',')) fields.push_back(f);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}
}

MetricsFile::MetricsFile(const std::string& path, const std::vector<std::string>& learner_columns,
                         bool cpu_known)
    : path_(path), columns_(learner_columns.size()), cpu_column_(cpu_known) {
  struct stat st {};
  const bool fresh = stat(path.c_str(), &st) != 0 || st.st_size == 0;
  file_ = std::fopen(path.c_str(), "a");
  if (file_ == nullptr) throw WriteFailure(path + ": " + std::strerror(errno));
  if (fresh) {
    std::string header = kFixedHeader;
    for (const auto& c : learner_columns) header += "," + c;
    header += ",updates_per_s,env_steps_per_s";
    if (cpu_column_) header += std::string(",") + kCpuColumn;
    header += "\n";
    std::fputs(header.c_str(), file_);
    std::fflush(file_);
  } else {
    std::ifstream in(path);
    std::string header;
    std::getline(in, header);
    cpu_column_ = EndsWith(header, std::string(",") + kCpuColumn);
  }
}

MetricsFile::~MetricsFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void MetricsFile::Write(const MetricsRow& r) {
  std::string line = fmt::format("{},{},{:.3f},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}", r.kind,
                                 r.step, r.wall_seconds, r.episode, r.value, r.length, r.eval_std,
                                 r.eval_min, r.eval_max);
  for (size_t i = 0; i < columns_; ++i) {
    line += fmt::format(",{:.6g}", i < r.learner.size() ? r.learner[i] : 0.0);
  }
  line += fmt::format(",{:.4g},{:.4g}", r.updates_per_second, r.env_steps_per_second);
  if (cpu_column_) line += fmt::format(",{:.3f}", r.cpu_seconds);
  line += "\n";
  if (std::fputs(line.c_str(), file_) < 0 || std::fflush(file_) != 0) {
    const int error = errno;
    std::clearerr(file_);
    throw WriteFailure(path_ + ": " + std::strerror(error));
  }
}

void TruncateMetricsAfter(const std::string& path, int64_t step) {
  std::ifstream in(path);
  if (!in) return;
  std::string text, line;
  bool header = true, dropped = false;
  while (std::getline(in, line)) {
    // Every row ends with a newline: a last line without one was cut, whatever its step.
    if (in.eof() && !header) {
      dropped = true;
      break;
    }
    bool keep = header;
    if (!header) {
      // kind,step,...: a row of a later step (or a torn last line) goes.
      const size_t a = line.find(','), b = a == std::string::npos ? a : line.find(',', a + 1);
      if (b != std::string::npos) {
        try {
          keep = std::stoll(line.substr(a + 1, b - a - 1)) <= step;
        } catch (const std::exception&) {
          keep = false;
        }
      }
    }
    header = false;
    if (keep) text += line + "\n";
    dropped |= !keep;
  }
  in.close();
  if (!dropped) return;
  // As the checkpoints (a resume removes a dead writer's temporary): a power loss leaves either
  // the old file or the new one, never an empty one.
  const std::string what = path + ": cannot rewrite it without the rows after step " +
                           std::to_string(step);
  try {
    io::AtomicWriteText(path, text);
  } catch (const std::exception& e) {
    throw WriteFailure(what + " (" + e.what() + ")");
  }
}

std::vector<MetricRow> ReadMetricRows(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read metrics file " + path);
  std::string header;
  std::getline(in, header);
  if (header.rfind(kFixedHeader, 0) != 0) {
    throw std::runtime_error(path + " is not a bsac metrics.csv (unexpected header)");
  }
  const std::vector<std::string> names = SplitCommas(header);
  const size_t cpu_at = static_cast<size_t>(
      std::find(names.begin(), names.end(), kCpuColumn) - names.begin());
  std::vector<MetricRow> rows;
  std::string line;
  while (std::getline(in, line)) {
    // The writer ends every row with a newline: a last line without one was cut (a crash, a
    // full disk), and so is a row short of the header's cpu_seconds, the last field.
    if (in.eof()) break;
    const std::vector<std::string> f = SplitCommas(line);
    if (f.size() < 5 || (cpu_at < names.size() && f.size() <= cpu_at)) continue;
    MetricRow r;
    try {
      r = {f[0], std::stod(f[1]), std::stod(f[2]), std::stod(f[3]), std::stod(f[4])};
    } catch (const std::exception&) {
      continue;
    }
    if (cpu_at < f.size()) {
      try {
        r.cpu = std::stod(f[cpu_at]);
      } catch (const std::exception&) {
        continue;
      }
    }
    // Several rows may share a step (episodes of several envs, an evaluation); a resumed
    // session writes again from its checkpoint's step, so a row at that step of the same kind
    // and episode count, or any later row, was the old session's.
    size_t keep = rows.size();
    bool resumed = false;
    while (keep > 0 && rows[keep - 1].step >= r.step) {
      const MetricRow& t = rows[keep - 1];
      resumed = resumed || t.step > r.step || (t.kind == r.kind && t.episode >= r.episode);
      --keep;
    }
    if (resumed) rows.resize(keep);
    rows.push_back(std::move(r));
  }
  return rows;
}

double RecentStepRate(const std::vector<MetricRow>& rows, double window) {
  if (rows.size() < 2) return NAN;
  const MetricRow& last = rows.back();
  size_t first = rows.size() - 1;
  while (first > 0 && rows[first].step > last.step - window) --first;
  const double steps = last.step - rows[first].step, wall = last.wall - rows[first].wall;
  return steps > 0 && wall > 0 ? steps / wall : NAN;
}

void ReadMetrics(const std::string& path, Curve* eval, Curve* train) {
  for (const MetricRow& r : ReadMetricRows(path)) {
    Curve* c = r.kind == "eval" ? eval : r.kind == "train" ? train : nullptr;
    if (c == nullptr) continue;
    c->step.push_back(r.step);
    c->value.push_back(r.value);
  }
}

}  // namespace bsac::engine
