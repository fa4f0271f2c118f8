#include "engine/sweep.h"

#include <fcntl.h>
#include <fnmatch.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "algo/registry.h"
#include "engine/checkpoint.h"
#include "engine/checkpoint_keeper.h"
#include "engine/grid_tables.h"
#include "engine/metrics.h"
#include "engine/report.h"
#include "engine/signals.h"
#include "engine/trainer.h"

#ifdef BSAC_WITH_MPI
#include <mpi.h>
#endif

extern char** environ;

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

algo::SettingValue ValueOf(const toml::node& node, const std::string& where) {
  if (const auto v = node.value_exact<bool>()) return *v;
  if (const auto v = node.value_exact<int64_t>()) return *v;
  if (const auto v = node.value_exact<double>()) return *v;
  if (const auto v = node.value_exact<std::string>()) return *v;
  throw std::invalid_argument(where + "must be a single value");
}

// A value as it appears in a run's name: strings without their quotes, a spec file by its
// stem, characters other than letters, digits, '.', '-' and '+' as '-'.
std::string NamePart(const algo::SettingValue& v) {
  std::string s = std::holds_alternative<std::string>(v) ? std::get<std::string>(v)
                                                         : algo::FormatSetting(v);
  if (s.find('/') != std::string::npos || (s.size() > 5 && s.substr(s.size() - 5) == ".toml")) {
    s = fs::path(s).stem().string();
  }
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != '+') c = '-';
  }
  return s;
}

using Settings = std::vector<std::pair<std::string, algo::SettingValue>>;

// The settings of a TOML table (keys that are not reserved).
Settings TableSettings(const toml::table& t, const std::string& where,
                       const std::vector<std::string>& reserved, std::vector<std::string>& errors) {
  Settings out;
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    if (std::find(reserved.begin(), reserved.end(), key) != reserved.end()) continue;
    try {
      out.emplace_back(key, ValueOf(node, where + "'" + key + "' "));
    } catch (const std::exception& e) {
      errors.push_back(e.what());
    }
  }
  return out;
}

struct Axis {
  std::string key;
  std::vector<algo::SettingValue> values;
};

}  // namespace

Grid ReadGrid(const std::string& path, const std::string& out) {
  toml::table doc;
  try {
    doc = toml::parse(ReadText(path), path);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << "grid " << path << ": TOML error at line " << e.source().begin.line << ": "
      << e.description();
    throw std::invalid_argument(s.str());
  }
  std::vector<std::string> errors;
  const std::string where = "grid " + path + ": ";

  // Base: top-level keys and [base].
  Settings base =
      TableSettings(doc, where, {"base", "axes", "variant", "variants", "reference", "comparison"}, errors);
  if (doc.contains("variants")) {
    errors.push_back(where + "variants are [[variant]] tables, each with a name (docs/sweep.md)");
  }
  if (const toml::table* b = doc["base"].as_table()) {
    const Settings more = TableSettings(*b, where + "[base] ", {}, errors);
    base.insert(base.end(), more.begin(), more.end());
  }

  // Axes, seed last in names and first in order.
  std::vector<Axis> axes;
  if (const toml::table* a = doc["axes"].as_table()) {
    for (const auto& [k, node] : *a) {
      Axis axis{std::string(k.str()), {}};
      const toml::array* values = node.as_array();
      if (values == nullptr || values->empty()) {
        errors.push_back(where + "axis '" + axis.key + "' must be a non-empty list of values");
        continue;
      }
      for (const auto& v : *values) {
        try {
          axis.values.push_back(ValueOf(v, where + "axis '" + axis.key + "' "));
        } catch (const std::exception& e) {
          errors.push_back(e.what());
        }
      }
      axes.push_back(std::move(axis));
    }
  } else if (doc.contains("axes")) {
    errors.push_back(where + "[axes] must be a table of lists");
  }
  std::stable_partition(axes.begin(), axes.end(), [](const Axis& a) { return a.key != "seed"; });

  // Variants, in file order: [[variant]] tables of overrides with a name and an optional
  // [variant.only] table of the axis values they apply to.
  struct Variant {
    std::string name;
    Settings settings;
    std::map<std::string, std::vector<algo::SettingValue>> only;
  };
  std::vector<Variant> variants;
  if (const toml::array* vs = doc["variant"].as_array()) {
    for (const auto& node : *vs) {
      const toml::table* t = node.as_table();
      const auto name = t != nullptr ? (*t)["name"].value<std::string>() : std::nullopt;
      if (!name || name->empty()) {
        errors.push_back(where + "each [[variant]] needs a name (a string)");
        continue;
      }
      Variant v{*name, {}, {}};
      const std::string vw = where + "variant '" + v.name + "': ";
      if (std::any_of(variants.begin(), variants.end(),
                      [&](const Variant& o) { return o.name == v.name; })) {
        errors.push_back(vw + "two variants have this name");
      }
      v.settings = TableSettings(*t, vw, {"name", "only"}, errors);
      if (const toml::table* only = (*t)["only"].as_table()) {
        for (const auto& [ok, on] : *only) {
          auto& vals = v.only[std::string(ok.str())];
          try {
            if (const toml::array* list = on.as_array()) {
              for (const auto& x : *list) vals.push_back(ValueOf(x, vw + "only "));
            } else {
              vals.push_back(ValueOf(on, vw + "only "));
            }
          } catch (const std::exception& e) {
            errors.push_back(e.what());
          }
        }
      }
      variants.push_back(std::move(v));
    }
  } else if (doc.contains("variant")) {
    errors.push_back(where + "variants are [[variant]] tables, each with a name");
  }
  if (variants.empty()) variants.push_back({"", {}, {}});

  Grid grid;
  grid.references = ReadReferences(doc, where, errors);

  // The product: seed slowest, then variants in file order, then the other axes.
  const Axis* seed_axis = nullptr;
  std::vector<const Axis*> others;
  for (const auto& a : axes) {
    if (a.key == "seed") {
      seed_axis = &a;
    } else {
      others.push_back(&a);
    }
  }
  const size_t seeds = seed_axis ? seed_axis->values.size() : 1;
  std::set<std::string> names;  // for collisions
  std::map<std::string, std::vector<std::string>> problems;  // message -> runs
  for (size_t s = 0; s < seeds; ++s) {
    for (const auto& v : variants) {
      std::vector<size_t> index(others.size(), 0);
      while (true) {
        Settings point;
        for (size_t i = 0; i < others.size(); ++i) {
          point.emplace_back(others[i]->key, others[i]->values[index[i]]);
        }
        if (seed_axis) point.emplace_back("seed", seed_axis->values[s]);
        bool applies = true;
        for (const auto& only : v.only) {
          const auto& allowed = only.second;
          const auto it = std::find_if(point.begin(), point.end(),
                                       [&](const auto& p) { return p.first == only.first; });
          if (it == point.end() ||
              std::find(allowed.begin(), allowed.end(), it->second) == allowed.end()) {
            applies = false;
          }
        }
        if (applies) {
          GridRun run;
          run.variant = v.name;
          run.name = v.name;
          for (const auto& [key, value] : point) {
            run.name += (run.name.empty() ? "" : "_") + key + "=" + NamePart(value);
          }
          if (run.name.empty()) run.name = "run";
          // Every problem of the run, each message once for the whole grid (with the runs it
          // concerns), so that one bad base key is one line, not one per run.
          const std::vector<const Settings*> layers = {&base, &v.settings, &point};
          // The algorithm first: it decides which keys exist.
          std::string algo_name = "bsac";
          for (const Settings* layer : layers) {
            for (const auto& [key, value] : *layer) {
              if (key == "algo" && std::holds_alternative<std::string>(value)) {
                algo_name = std::get<std::string>(value);
              }
            }
          }
          bool ok = true;
          const auto problem = [&](const std::string& what) {
            ok = false;
            problems[what].push_back(run.name);
          };
          try {
            RunConfig c(algo_name);
            c.threads = 1;
            for (const Settings* layer : layers) {
              for (const auto& [key, value] : *layer) {
                try {
                  c.Set(key, value);
                } catch (const std::invalid_argument& e) {
                  problem(e.what());
                }
              }
            }
            c.ResolveImplied();
            c.out = (fs::path(out) / run.name).string();
            std::FILE* null = std::fopen("/dev/null", "w");
            try {
              Trainer check(c, null != nullptr ? null : stderr);  // ranges, task, BSN
            } catch (const std::invalid_argument& e) {
              problem(e.what());
            }
            if (null != nullptr) std::fclose(null);
            if (ok && !names.insert(run.name).second) {
              problem("two runs of the grid have the name " + run.name +
                      " (values that differ only in characters a folder name cannot keep?)");
            }
            if (ok) {
              run.config = std::move(c);
              grid.runs.push_back(std::move(run));
            }
          } catch (const std::invalid_argument& e) {
            problem(e.what());  // an unknown algorithm
          }
        }
        size_t i = 0;
        for (; i < index.size(); ++i) {
          if (++index[i] < others[i]->values.size()) break;
          index[i] = 0;
        }
        if (i == index.size()) break;
      }
    }
  }
  for (const auto& [what, runs] : problems) {
    std::string e = where + what + " (";
    if (runs.size() == 1) {
      e += "run " + runs[0];
    } else {
      e += std::to_string(runs.size()) + " runs: " + runs[0] + ", ...";
    }
    errors.push_back(e + ")");
  }
  if (grid.runs.empty() && errors.empty()) errors.push_back(where + "the grid has no runs");
  if (doc.contains("comparison")) {
    std::set<std::string> groups;
    for (const auto& r : grid.runs) groups.insert(WithoutSeed(r.name));
    std::string known;
    for (const auto& g : groups) known += (known.empty() ? "" : ", ") + g;
    for (GridComparison& c : ReadComparisons(doc, where, errors)) {
      bool ok = true;
      for (const std::string& name : {c.a, c.b}) {
        if (!groups.count(name)) {
          errors.push_back(where + "[[comparison]] names '" + name +
                           "', which is no group of this grid (its groups: " + known + ")");
          ok = false;
        }
      }
      if (ok) grid.comparisons.push_back(std::move(c));
    }
  }
  if (!errors.empty()) {
    std::string all = fmt::format("{} error(s) in the grid; nothing was started:", errors.size());
    for (const auto& e : errors) all += "\n  " + e;
    throw std::invalid_argument(all);
  }
  std::string resolved = "# The resolved grid of " + path +
                         " (written by bsac sweep): every run with its settings.\n";
  for (const auto& ref : grid.references) {
    resolved += "\n[[reference]]\nenv = " + algo::FormatSetting(ref.env) + "\nlabel = " +
                algo::FormatSetting(ref.label) + "\nmetric = " + algo::FormatSetting(ref.metric) +
                (ref.episodes > 0 ? "\nepisodes = " + std::to_string(ref.episodes)
                                  : "\nsteps = " + std::to_string(ref.steps)) +
                "\nreturn = " + algo::FormatSetting(ref.value) + "\n";
  }
  for (const auto& c : grid.comparisons) {
    resolved += "\n[[comparison]]\na = " + algo::FormatSetting(c.a) + "\nb = " +
                algo::FormatSetting(c.b) + "\nlabel = " + algo::FormatSetting(c.label) + "\n";
  }
  for (const auto& r : grid.runs) {
    resolved += "\n[[run]]\nname = " + algo::FormatSetting(r.name) +
                "\ngrid_variant = " + algo::FormatSetting(r.variant) + "\n";
    resolved += ToToml(r.config).substr(ToToml(r.config).find('\n') + 1);
  }
  grid.resolved_toml = resolved;
  return grid;
}

void ParseShard(const std::string& text, SweepOptions& options) {
  const size_t slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    size_t used = 0;
    const int i = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("");
    const std::string n_text = text.substr(slash + 1);
    const int n = std::stoi(n_text, &used);
    if (used != n_text.size() || n < 1 || i < 0 || i >= n) throw std::invalid_argument("");
    options.shard_index = i;
    options.shard_count = n;
  } catch (const std::exception&) {
    throw std::invalid_argument("--shard '" + text + "': give i/N with 0 <= i < N, e.g. 0/4");
  }
}

namespace {

enum class State { kPending, kRunning, kInterrupted, kDone, kFailed };

const char* Name(State s) {
  switch (s) {
    case State::kPending: return "pending";
    case State::kRunning: return "running";
    case State::kInterrupted: return "interrupted";
    case State::kDone: return "done";
    case State::kFailed: return "failed";
  }
  return "?";
}

struct RunFiles {
  fs::path folder, config, log, failed, pid;
};

RunFiles FilesOf(const std::string& out, const GridRun& r) {
  const fs::path meta = fs::path(out) / ".sweep";
  return {fs::path(out) / r.name, meta / (r.name + ".toml"), meta / (r.name + ".log"),
          meta / (r.name + ".failed"), meta / (r.name + ".pid")};
}

// The step of the run's newest readable checkpoint, -1 without one.
int64_t CheckpointStep(const fs::path& folder) {
  const auto all = CheckpointKeeper::List((folder / "checkpoints").string());
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    try {
      return ReadCheckpointInfo(*it).step;
    } catch (const std::exception&) {
      // A damaged file: the one before it is the newest valid checkpoint.
    }
  }
  return -1;
}

bool Alive(const fs::path& pid_file) {
  std::ifstream in(pid_file);
  long pid = 0;
  if (!(in >> pid) || pid <= 0) return false;
  return kill(static_cast<pid_t>(pid), 0) == 0;
}

State StateOf(const RunFiles& f, const GridRun& r, int64_t* step) {
  *step = CheckpointStep(f.folder);
  if (*step >= r.config.steps) return State::kDone;
  if (fs::exists(f.pid) && Alive(f.pid)) return State::kRunning;
  if (fs::exists(f.failed)) return State::kFailed;
  return *step >= 0 ? State::kInterrupted : State::kPending;
}

// A time estimate in words: "under a minute", "25 min", "3.8 h".
std::string Duration(double seconds) {
  if (seconds < 60) return "under a minute";
  if (seconds < 3600) return fmt::format("{:.0f} min", seconds / 60);
  return fmt::format("{:.1f} h", seconds / 3600);
}

// A run's metrics rows; none where the file is missing or unreadable (then no estimate).
std::vector<MetricRow> RowsOf(const RunFiles& f) {
  try {
    return ReadMetricRows((f.folder / "metrics.csv").string());
  } catch (const std::exception&) {
    return {};
  }
}

// Wall seconds per env step of each group's finished runs, averaged (a group: the runs that
// differ only in the seed, as WithoutSeed names them).
std::map<std::string, double> GroupPace(const std::string& out, const Grid& grid) {
  std::map<std::string, std::vector<double>> each;
  for (const GridRun& r : grid.runs) {
    const RunFiles f = FilesOf(out, r);
    int64_t step = -1;
    if (StateOf(f, r, &step) != State::kDone) continue;
    const std::vector<MetricRow> rows = RowsOf(f);
    if (!rows.empty() && rows.back().step > 0 && rows.back().wall > 0) {
      each[WithoutSeed(r.name)].push_back(rows.back().wall / rows.back().step);
    }
  }
  std::map<std::string, double> pace;
  for (const auto& [group, values] : each) {
    for (double v : values) pace[group] += v / values.size();
  }
  return pace;
}

// The wall time that runs still need, added up run by run.
struct ToGo {
  double seconds = 0;
  int estimated = 0, unknown = 0;
  // Adds a run that will run and returns the words for its estimate (" (...)", or "" without
  // one): a started run from its pace over its last 50k env steps (a running run is at its
  // newest row, an interrupted one resumes from its checkpoint), a pending one from the
  // finished runs of its group.
  std::string Add(const std::string& out, const GridRun& r, State s, int64_t step,
                  const std::map<std::string, double>& pace) {
    if (s == State::kPending) {
      const auto it = pace.find(WithoutSeed(r.name));
      if (it == pace.end()) {
        ++unknown;
        return "";
      }
      const double left = it->second * double(r.config.steps);
      seconds += left;
      ++estimated;
      return fmt::format(" (about {}, as its group's finished runs took)", Duration(left));
    }
    const std::vector<MetricRow> rows = RowsOf(FilesOf(out, r));
    const double rate = RecentStepRate(rows, 50000);
    if (!std::isfinite(rate)) {
      ++unknown;
      return "";
    }
    const double at = s == State::kRunning ? std::max(rows.back().step, double(step))
                                           : double(std::max<int64_t>(step, 0));
    const double left = std::max(0.0, double(r.config.steps) - at) / rate;
    seconds += left;
    ++estimated;
    return fmt::format(" ({:.0f} env steps/s {}: about {} to go)", rate,
                       s == State::kRunning ? "lately" : "when it stopped", Duration(left));
  }
  // "about 13.8 h to go over 6 runs, run after run (2 at once: about 6.9 h); ..."
  std::string Summary(int jobs) const {
    const char* why = "not yet evaluated, or no finished run of their group";
    if (estimated == 0) {
      return fmt::format("{} run{} to go, none with an estimate yet ({})", unknown,
                         unknown == 1 ? "" : "s", why);
    }
    std::string text = fmt::format("about {} to go over {} run{}, run after run",
                                   Duration(seconds), estimated, estimated == 1 ? "" : "s");
    if (jobs > 1) text += fmt::format(" ({} at once: about {})", jobs, Duration(seconds / jobs));
    if (unknown > 0) text += fmt::format("; {} more without an estimate ({})", unknown, why);
    return text;
  }
};

std::string LastLines(const fs::path& log, size_t count) {
  std::ifstream in(log);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    // Progress lines end in carriage returns; keep the last state of each.
    const size_t cr = line.find_last_of('\r', line.size() >= 2 ? line.size() - 2 : 0);
    if (cr != std::string::npos) line = line.substr(cr + 1);
    if (!line.empty()) lines.push_back(line);
  }
  std::string s;
  for (size_t i = lines.size() > count ? lines.size() - count : 0; i < lines.size(); ++i) {
    s += lines[i] + "\n";
  }
  return s;
}

// "" when the run folder's config.toml (if any) holds the grid's settings for the run (where it
// lives and its thread count aside), else the first key that differs. A grid may plan more steps
// than the folder's run (which `bsac resume --steps` then extends) unless the algorithm's
// settings are tied to the budget. *planned (if given): the folder's planned steps, -1 without a
// config.
std::string SettingsDiffer(const fs::path& folder, const RunConfig& want,
                           int64_t* planned = nullptr) {
  if (planned != nullptr) *planned = -1;
  const fs::path file = folder / "config.toml";
  if (!fs::exists(file)) return "";
  RunConfig have;
  try {
    ApplyToml(ReadText(file.string()), file.string(), have);
  } catch (const std::exception& e) {
    return e.what();
  }
  if (have.algo != want.algo) return "algo is " + have.algo + ", the grid says " + want.algo;
  if (planned != nullptr) *planned = have.steps;
  if (have.steps < want.steps) {
    const std::string bound = algo::BudgetBound(want.algo, want.learner());
    if (!bound.empty()) {
      return fmt::format("steps is {}, the grid says {}, and {} cannot be extended: {}",
                         have.steps, want.steps, want.algo, bound);
    }
  }
  for (const auto& e : EngineSettingsTable().entries()) {
    const std::string& k = e.desc.key;
    if (k == "out" || k == "threads" || k == "verbosity") continue;
    if (k == "steps" && have.steps < want.steps) continue;  // extended (checked above)
    if (have.Get(k) != want.Get(k)) {
      return k + " is " + algo::FormatSetting(have.Get(k)) + ", the grid says " +
             algo::FormatSetting(want.Get(k));
    }
  }
  for (const auto& d : want.learner().descs()) {
    if (have.Get(d.key) != want.Get(d.key)) {
      return d.key + " is " + algo::FormatSetting(have.Get(d.key)) + ", the grid says " +
             algo::FormatSetting(want.Get(d.key));
    }
  }
  return "";
}

// The first of `dirs` that holds a finished record of the run (RECORDS/<name>/: config.toml with
// the grid's settings and budget, metrics.csv with its evaluation at the budget), "" for none.
// *why_not: why a record that is there was not taken ("" when none is there).
std::string RecordOf(const std::vector<std::string>& dirs, const GridRun& r, std::string* why_not) {
  why_not->clear();
  for (const std::string& dir : dirs) {
    const fs::path folder = fs::path(dir) / r.name;
    if (!fs::exists(folder / "config.toml") || !fs::exists(folder / "metrics.csv")) continue;
    int64_t planned = -1;
    std::string differs = SettingsDiffer(folder, r.config, &planned);
    if (differs.empty() && planned != r.config.steps) {
      // A record has no checkpoint to extend.
      differs = fmt::format("steps is {}, the grid says {}", planned, r.config.steps);
    }
    if (!differs.empty()) {
      *why_not = fmt::format("its record in {} holds other settings: {}", dir, differs);
      continue;
    }
    double last_eval = -1;
    try {
      for (const MetricRow& row : ReadMetricRows((folder / "metrics.csv").string())) {
        if (row.kind == "eval") last_eval = std::max(last_eval, row.step);
      }
    } catch (const std::exception& e) {
      *why_not = fmt::format("its record in {} cannot be read: {}", dir, e.what());
      continue;
    }
    if (last_eval < static_cast<double>(r.config.steps)) {
      *why_not = fmt::format("its record in {} ends at evaluation step {} of {}", dir,
                             std::max(last_eval, 0.0), r.config.steps);
      continue;
    }
    return dir;
  }
  return "";
}

std::string SelfExecutable() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw std::runtime_error("sweep: cannot find the bsac executable (/proc/self/exe)");
  return std::string(buf, static_cast<size_t>(n));
}

pid_t Spawn(const std::vector<std::string>& args, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    throw std::runtime_error("sweep: cannot start " + args[0] + ": " + std::strerror(rc));
  }
  return pid;
}

// Where a sweep process takes its next run from: its own queue, or (under MPI) rank 0's.
class Dispatcher {
 public:
  virtual ~Dispatcher() = default;
  // The next run to start (an index into the grid), -1 when none is to be had now.
  virtual int Next() = 0;
  // No run will come any more (the queue is empty, or stopping).
  virtual bool Finished() const = 0;
  // Called every poll: answers other processes (rank 0).
  virtual void Serve() {}
  virtual void Stop() { stopping_ = true; }
  // The process may leave once its own runs are over.
  virtual bool MayLeave() const { return Finished(); }

 protected:
  bool stopping_ = false;
};

class LocalDispatcher : public Dispatcher {
 public:
  explicit LocalDispatcher(std::vector<int> queue) : queue_(std::move(queue)) {}
  int Next() override { return stopping_ || next_ >= queue_.size() ? -1 : queue_[next_++]; }
  bool Finished() const override { return stopping_ || next_ >= queue_.size(); }

 protected:
  std::vector<int> queue_;
  size_t next_ = 0;
};

#ifdef BSAC_WITH_MPI
constexpr int kRequestTag = 17, kAssignTag = 18;

// Rank 0: its own queue, from which it also answers the other ranks' requests (-1: no more).
class RootDispatcher : public LocalDispatcher {
 public:
  RootDispatcher(std::vector<int> queue, int ranks)
      : LocalDispatcher(std::move(queue)), ranks_(ranks) {}
  void Serve() override {
    int flag = 0;
    MPI_Status status;
    while (MPI_Iprobe(MPI_ANY_SOURCE, kRequestTag, MPI_COMM_WORLD, &flag, &status) == MPI_SUCCESS &&
           flag) {
      int ignored = 0;
      MPI_Recv(&ignored, 1, MPI_INT, status.MPI_SOURCE, kRequestTag, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
      const int index = Next();
      MPI_Send(&index, 1, MPI_INT, status.MPI_SOURCE, kAssignTag, MPI_COMM_WORLD);
      if (index < 0) ++retired_;
    }
  }
  bool MayLeave() const override { return Finished() && retired_ == ranks_ - 1; }

 private:
  int ranks_, retired_ = 0;
};

// Other ranks: one request at a time to rank 0.
class WorkerDispatcher : public Dispatcher {
 public:
  int Next() override {
    if (finished_) return -1;
    if (!waiting_) {
      const int ask = 0;
      MPI_Send(&ask, 1, MPI_INT, 0, kRequestTag, MPI_COMM_WORLD);
      MPI_Irecv(&reply_, 1, MPI_INT, 0, kAssignTag, MPI_COMM_WORLD, &request_);
      waiting_ = true;
    }
    int flag = 0;
    MPI_Test(&request_, &flag, MPI_STATUS_IGNORE);
    if (!flag) return -1;
    waiting_ = false;
    if (reply_ < 0) finished_ = true;
    // A run assigned while stopping is not started; its state stays on disk for next time.
    return stopping_ ? -1 : reply_;
  }
  // Leaving needs rank 0's last word, so that it knows this rank is done.
  bool Finished() const override { return finished_; }
  void Stop() override { stopping_ = true; }

 private:
  bool waiting_ = false, finished_ = false;
  int reply_ = -1;
  MPI_Request request_{};
};

// MPI is used when the process was started by an MPI launcher.
bool UnderMpi() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMI_SIZE") != nullptr ||
         std::getenv("PMIX_RANK") != nullptr;
}
#endif

int RunSweepRanked(const SweepOptions& o, std::ostream& out, std::ostream& err, int rank,
                   int ranks) {
  Grid grid;
  try {
    grid = ReadGrid(o.grid, o.out);
  } catch (const std::invalid_argument& e) {
    if (rank == 0) err << "bsac sweep: " << e.what() << "\n";
    return 2;
  }
  const fs::path meta = fs::path(o.out) / ".sweep";
  const std::string who = ranks > 1 ? fmt::format("bsac sweep [rank {}]: ", rank) : "bsac sweep: ";
  // --runs: checked against the whole grid (not the shard), so that a typo is an error on every
  // machine of a sharded sweep alike.
  const auto matches = [](const std::string& pattern, const GridRun& r) {
    return fnmatch(pattern.c_str(), r.name.c_str(), 0) == 0;
  };
  const auto selected = [&](const GridRun& r) {
    return o.runs.empty() || std::any_of(o.runs.begin(), o.runs.end(),
                                         [&](const std::string& p) { return matches(p, r); });
  };
  for (const std::string& pattern : o.runs) {
    if (std::none_of(grid.runs.begin(), grid.runs.end(),
                     [&](const GridRun& r) { return matches(pattern, r); })) {
      if (rank == 0) {
        err << fmt::format("bsac sweep: --runs '{}' matches no run of {} (its first run: {}; "
                           "--list shows them all)\n",
                           pattern, o.grid, grid.runs.front().name);
      }
      return 2;
    }
  }
  // After every check, so that a bad --runs leaves the folder as it was. --list only reads: the
  // folder's grid.toml stays the record of the grid that ran.
  if (rank == 0 && !o.list) {
    fs::create_directories(meta);
    std::ofstream g(fs::path(o.out) / "grid.toml");
    g << grid.resolved_toml;
    if (!g) throw std::runtime_error("sweep: cannot write " + (fs::path(o.out) / "grid.toml").string());
  }
  std::vector<const GridRun*> mine;
  std::vector<int> mine_index;
  for (size_t i = 0; i < grid.runs.size(); ++i) {
    if (static_cast<int>(i % o.shard_count) == o.shard_index && selected(grid.runs[i])) {
      mine.push_back(&grid.runs[i]);
      mine_index.push_back(static_cast<int>(i));
    }
  }

  if (o.list) {
    if (rank != 0) return 0;
    out << fmt::format("{} runs", grid.runs.size());
    if (o.shard_count > 1) out << fmt::format(", {} in shard {}/{}", mine.size(), o.shard_index, o.shard_count);
    if (!o.runs.empty()) {
      out << (o.shard_count > 1 ? " by --runs" : fmt::format(", {} selected by --runs", mine.size()));
    }
    out << "\n";
    const std::map<std::string, double> pace = GroupPace(o.out, grid);
    ToGo to_go;
    for (const GridRun* r : mine) {
      int64_t step = -1;
      const RunFiles f = FilesOf(o.out, *r);
      const State s = StateOf(f, *r, &step);
      std::string what = Name(s);
      int64_t planned = -1;
      const std::string differs = SettingsDiffer(f.folder, r->config, &planned);
      bool will_run = differs.empty() && s != State::kDone && s != State::kFailed;
      if (s == State::kInterrupted && planned >= 0 && planned < r->config.steps &&
          step >= planned) {
        what = fmt::format("done at step {}; the grid extends it to {}", step, r->config.steps);
      } else if (s == State::kInterrupted || s == State::kRunning) {
        what += fmt::format(" at step {} of {}", std::max<int64_t>(step, 0), r->config.steps);
      }
      std::string why_not, record;
      if (s == State::kPending && !o.recorded.empty()) {
        record = RecordOf(o.recorded, *r, &why_not);
        will_run = will_run && record.empty();
      }
      if (will_run) what += to_go.Add(o.out, *r, s, step, pace);
      if (!differs.empty()) what = "its folder holds other settings: " + differs;
      if (!record.empty()) {
        what = "recorded in " + record;
      } else if (!why_not.empty()) {
        what += " (" + why_not + ")";
      }
      if (s == State::kFailed) {
        std::string first = LastLines(f.failed, 1);
        if (!first.empty() && first.back() == '\n') first.pop_back();
        what += ": " + first;
      }
      out << fmt::format("  {:<60} {}\n", r->name, what);
    }
    if (to_go.estimated > 0 || to_go.unknown > 0) out << to_go.Summary(o.jobs) << "\n";
    return 0;
  }

  const std::string program = o.program.empty() ? SelfExecutable() : o.program;
  // Under MPI one run per rank unless asked: the ranks are the parallelism.
  const int jobs = o.jobs > 0 ? o.jobs
                   : ranks > 1 ? 1
                               : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  InstallStopSignals();
  std::map<pid_t, const GridRun*> running;
  int done = 0, failed = 0, recorded = 0;
  std::unique_ptr<Dispatcher> dispatcher;
  if (rank == 0) {
    // Rank 0 reads the states and holds the queue, and says what the queue will take, as
    // --list estimates it (a failed run retried counts as started or pending by its checkpoint).
    std::vector<int> queue;
    const std::map<std::string, double> pace = GroupPace(o.out, grid);
    ToGo to_go;
    for (size_t k = 0; k < mine.size(); ++k) {
      const GridRun* r = mine[k];
      int64_t step = -1;
      const RunFiles f = FilesOf(o.out, *r);
      const State s = StateOf(f, *r, &step);
      const std::string differs = SettingsDiffer(f.folder, r->config);
      if (s == State::kPending && !o.recorded.empty()) {
        std::string why_not;
        if (!RecordOf(o.recorded, *r, &why_not).empty()) {
          ++recorded;
          continue;
        }
        if (!why_not.empty()) out << who << r->name << ": " << why_not << "; it runs\n";
      }
      if (!differs.empty()) {
        ++failed;
        err << who << r->name << ": its folder " << f.folder.string()
            << " holds a run with other settings (" << differs
            << "); move the folder away or give the grid its settings back\n";
      } else if (s == State::kDone) {
        ++done;
      } else if (s == State::kRunning) {
        out << who << r->name << " is running in another process; skipped\n";
      } else if (s == State::kFailed && !o.retry_failed) {
        ++failed;
        err << who << r->name << " failed before (--retry-failed runs it again):\n"
            << LastLines(f.failed, 5);
      } else {
        queue.push_back(mine_index[k]);
        const State from = s != State::kFailed ? s
                           : step >= 0             ? State::kInterrupted
                                                   : State::kPending;
        to_go.Add(o.out, *r, from, step, pace);
      }
    }
    out << fmt::format("{}{} runs in {}{}; {} done, {}{} to run, {} at once{}\n", who, mine.size(),
                       o.out,
                       o.runs.empty() ? "" : " (selected by --runs)",
                       done,
                       o.recorded.empty() ? "" : fmt::format("{} recorded, ", recorded),
                       queue.size(), jobs,
                       ranks > 1 ? fmt::format(" on each of {} ranks", ranks) : "");
    if (to_go.estimated > 0) out << who << to_go.Summary(jobs * ranks) << "\n";
#ifdef BSAC_WITH_MPI
    if (ranks > 1) {
      dispatcher = std::make_unique<RootDispatcher>(std::move(queue), ranks);
    } else {
      dispatcher = std::make_unique<LocalDispatcher>(std::move(queue));
    }
#else
    dispatcher = std::make_unique<LocalDispatcher>(std::move(queue));
#endif
  } else {
#ifdef BSAC_WITH_MPI
    dispatcher = std::make_unique<WorkerDispatcher>();
#endif
  }
  out.flush();
  bool stopping = false;
  while (!running.empty() || !dispatcher->MayLeave()) {
    dispatcher->Serve();
    if (StopRequested() && !stopping) {
      stopping = true;
      dispatcher->Stop();
      out << who << "stopping: every running run writes a checkpoint\n";
      out.flush();
      for (const auto& [child, run] : running) kill(child, SIGTERM);
    }
    while (static_cast<int>(running.size()) < jobs) {
      const int index = dispatcher->Next();
      if (index < 0) break;
      const GridRun& r = grid.runs[static_cast<size_t>(index)];
      const RunFiles f = FilesOf(o.out, r);
      fs::remove(f.failed);
      std::vector<std::string> args;
      const int64_t step = CheckpointStep(f.folder);
      if (step >= 0) {
        // The grid's steps: more than the folder's planned ones extend the run.
        args = {program, "resume", f.folder.string(), "--threads",
                std::to_string(r.config.threads), "--steps", std::to_string(r.config.steps)};
      } else {
        // Nothing to continue: a folder without a checkpoint starts afresh.
        fs::remove_all(f.folder);
        std::ofstream(f.config) << ToToml(r.config);
        args = {program, "train", "--config", f.config.string()};
      }
      const pid_t pid = Spawn(args, f.log);
      std::ofstream(f.pid) << pid << "\n";
      running[pid] = &r;
      out << fmt::format("{}{} {} (pid {})\n", who, step >= 0 ? "resuming" : "starting", r.name,
                         pid);
      out.flush();
    }
    int status = 0;
    const pid_t pid = running.empty() ? 0 : waitpid(-1, &status, WNOHANG);
    if (pid == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const GridRun& r = *it->second;
    running.erase(it);
    const RunFiles f = FilesOf(o.out, r);
    fs::remove(f.pid);
    const bool exited = WIFEXITED(status);
    const int code = exited ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (CheckpointStep(f.folder) >= r.config.steps) {
      ++done;
      out << who << r.name << " done\n";
    } else if (exited && code == 0) {
      out << fmt::format("{}{} stopped at step {}\n", who, r.name, CheckpointStep(f.folder));
    } else if (stopping && !exited && (WTERMSIG(status) == SIGTERM || WTERMSIG(status) == SIGINT)) {
      // Our stop reached a run that was still starting, before it handled signals: it stopped
      // (at its last checkpoint, or before any), it did not fail.
      out << fmt::format("{}{} stopped while starting (step {})\n", who, r.name,
                         std::max<int64_t>(CheckpointStep(f.folder), 0));
    } else {
      ++failed;
      std::ofstream(f.failed) << fmt::format("exit code {}; the end of {}:\n", code, f.log.string())
                              << LastLines(f.log, 5);
      err << fmt::format("{}{} failed (exit code {}); the end of its log {}:\n", who, r.name,
                         code, f.log.string())
          << LastLines(f.log, 5);
    }
    out.flush();
  }
  if (stopping || StopRequested()) {
    out << who << "stopped; run the same command again to continue\n";
    return 0;
  }
  if (ranks == 1) {
    out << fmt::format("{}{} of {} runs done{}, {} failed\n", who, done + recorded, mine.size(),
                       recorded > 0 ? fmt::format(" ({} of them recorded)", recorded) : "",
                       failed);
  } else {
    out << fmt::format("{}{} runs done by this rank, {} failed\n", who, done + recorded, failed);
  }
  return failed > 0 ? 1 : 0;
}

}  // namespace

int RunSweep(const SweepOptions& o, std::ostream& out, std::ostream& err) {
#ifdef BSAC_WITH_MPI
  if (UnderMpi() && !o.list) {
    MPI_Init(nullptr, nullptr);
    int rank = 0, ranks = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    int code = 0;
    try {
      code = RunSweepRanked(o, out, err, rank, ranks);
    } catch (...) {
      MPI_Abort(MPI_COMM_WORLD, 2);
      throw;
    }
    // The sweep's result is the worst of the ranks'.
    int worst = 0;
    MPI_Allreduce(&code, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    MPI_Finalize();
    return worst;
  }
#endif
  return RunSweepRanked(o, out, err, 0, 1);
}

}  // namespace bsac::engine
