#include "engine/report.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include "algo/registry.h"
#include "engine/config.h"
#include "engine/grid_tables.h"
#include "engine/metrics.h"
#include "engine/plot.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Run {
  std::string name;
  fs::path folder;
  RunConfig config;
  std::vector<double> eval_step, eval_return;
  std::vector<double> train_episode_step, train_return;  // in episode order
  std::vector<double> row_step, row_wall, row_cpu;        // every row: step, wall, CPU seconds
  std::string ran_on;                                     // from sessions.toml (RanOn)
  double last_eval_step() const { return eval_step.empty() ? 0 : eval_step.back(); }
};

// metrics.csv's history (ReadMetricRows: without the rows a resume replaced).
void ReadRun(const fs::path& csv, Run& run) {
  for (const MetricRow& r : ReadMetricRows(csv.string())) {
    run.row_step.push_back(r.step);
    run.row_wall.push_back(r.wall);
    run.row_cpu.push_back(r.cpu);
    if (r.kind == "eval") {
      run.eval_step.push_back(r.step);
      run.eval_return.push_back(r.value);
    } else if (r.kind == "train") {
      run.train_episode_step.push_back(r.step);
      run.train_return.push_back(r.value);
    }
  }
}

// Where a run ran, from its sessions.toml (engine/provenance.h): "CPU, kernels / OpenBLAS
// core, commit", one entry per change, each from the step it began at.
std::string RanOn(const fs::path& file) {
  if (!fs::exists(file)) return "not recorded";
  toml::table sessions;
  try {
    sessions = toml::parse(ReadText(file), file.string());
  } catch (const std::exception&) {
    return "sessions.toml unreadable";
  }
  const toml::array* list = sessions["session"].as_array();
  if (list == nullptr || list->empty()) return "sessions.toml has no sessions";
  std::string text, last;
  for (const auto& node : *list) {
    const toml::table* t = node.as_table();
    if (t == nullptr) continue;
    const auto field = [t](const char* key) { return (*t)[key].value_or(std::string("?")); };
    const std::string where = fmt::format("{}, {} / {}, {}", field("cpu"), field("kernels"),
                                          field("blas_core"), field("commit"));
    if (where == last) continue;
    text += fmt::format("{}{} (from step {})", text.empty() ? "" : "; ", where,
                        (*t)["from_step"].value_or(int64_t{0}));
    last = where;
  }
  return text;
}

}  // namespace

std::string WithoutSeed(const std::string& name) {
  const auto digits_end = [](const std::string& s, size_t at) {
    while (at < s.size() && std::isdigit(static_cast<unsigned char>(s[at]))) ++at;
    return at;
  };
  std::string s = name;
  size_t at = 0;
  while ((at = s.find("seed=", at)) != std::string::npos) {
    const size_t stop = digits_end(s, at + 5);
    if (stop == at + 5) {
      at += 5;
      continue;
    }
    const size_t from = at > 0 && (s[at - 1] == '_' || s[at - 1] == '-') ? at - 1 : at;
    s.erase(from, stop - from);
    at = from;
  }
  const size_t dash = s.rfind("-s");
  if (dash != std::string::npos && dash + 2 < s.size() && digits_end(s, dash + 2) == s.size()) {
    s.erase(dash);
  }
  return s.empty() ? name : s;
}

namespace {

struct Group {
  std::string label, env;
  std::vector<const Run*> runs;
};

// The run names without the seed: the label before groups that shared it were told apart.
std::string BaseLabel(const Group& g) { return WithoutSeed(g.runs.front()->name); }

// The best mean over the seeds `runs` of the evaluations at steps <= b that every one of them
// has: the TD3 paper's "max average return".
double MaxMeanEval(const std::vector<const Run*>& runs, int64_t b) {
  std::map<double, std::vector<double>> at;
  for (const Run* r : runs) {
    for (size_t i = 0; i < r->eval_step.size() && r->eval_step[i] <= b; ++i) {
      at[r->eval_step[i]].push_back(r->eval_return[i]);
    }
  }
  double best = NAN;
  for (const auto& [x, values] : at) {
    if (values.size() != runs.size()) continue;
    double m = 0;
    for (double v : values) m += v / values.size();
    if (!(m <= best)) best = m;
  }
  return best;
}

std::string Num(double v) {
  if (!std::isfinite(v)) return "-";
  return fmt::format("{:.0f}", v);
}

std::string Steps(int64_t b) {
  if (b % 1000000 == 0) return fmt::format("{}M", b / 1000000);
  if (b % 1000 == 0) return fmt::format("{}k", b / 1000);
  return std::to_string(b);
}

// A per-row column of a run (row_wall, row_cpu) at its last row at or before step b; `none`
// before its first row.
double At(const Run& r, const std::vector<double>& column, int64_t b, double none) {
  double v = none;
  for (size_t i = 0; i < r.row_step.size() && r.row_step[i] <= b; ++i) v = column[i];
  return v;
}

std::string Hours(double seconds) {
  return std::isfinite(seconds) ? fmt::format("{:.2f}", seconds / 3600) : "-";
}

// The paper's metric at training episode e (from 1): the mean return of episodes e - 99 to e
// (of all of them before the 100th); NaN when the run has not finished e episodes.
double TrainAverageAtEpisode(const Run& r, size_t e) {
  if (e == 0 || e > r.train_return.size()) return NAN;
  const size_t from = e > 100 ? e - 100 : 0;
  double s = 0;
  for (size_t i = from; i < e; ++i) s += r.train_return[i];
  return s / static_cast<double>(e - from);
}

// The same at env step b: over the episodes finished by then.
double TrainAverageAt(const Run& r, int64_t b) {
  size_t e = 0;
  while (e < r.train_return.size() && r.train_episode_step[e] <= b) ++e;
  return TrainAverageAtEpisode(r, e);
}

// Mean and +- one standard error at each x every run has (a 95% interval of 2 or 3 seeds is
// too wide to read the curves under it).
Band EvalBand(const Group& g, const std::string& label) {
  Band band;
  band.label = label;
  std::map<double, std::vector<double>> at;
  for (const Run* r : g.runs) {
    for (size_t i = 0; i < r->eval_step.size(); ++i) at[r->eval_step[i]].push_back(r->eval_return[i]);
  }
  for (const auto& [x, values] : at) {
    if (values.size() != g.runs.size()) continue;
    const SeedStats s = Summarize(values);
    band.x.push_back(x);
    band.mean.push_back(s.mean);
    band.lo.push_back(s.mean - s.se);
    band.hi.push_back(s.mean + s.se);
  }
  return band;
}

Band TrainBand(const Group& g, const std::string& label) {
  Band band;
  band.label = label;
  size_t episodes = SIZE_MAX;
  for (const Run* r : g.runs) episodes = std::min(episodes, r->train_return.size());
  if (episodes == SIZE_MAX || episodes == 0) return band;
  const size_t stride = std::max<size_t>(1, episodes / 300);
  std::vector<std::vector<double>> running(g.runs.size());
  for (size_t k = 0; k < g.runs.size(); ++k) {
    const auto& v = g.runs[k]->train_return;
    double sum = 0;
    for (size_t e = 0; e < episodes; ++e) {
      sum += v[e];
      if (e >= 100) sum -= v[e - 100];
      running[k].push_back(sum / static_cast<double>(std::min<size_t>(e + 1, 100)));
    }
  }
  for (size_t e = 0; e < episodes; e += stride) {
    std::vector<double> values;
    for (const auto& r : running) values.push_back(r[e]);
    const SeedStats s = Summarize(values);
    band.x.push_back(static_cast<double>(e + 1));
    band.mean.push_back(s.mean);
    band.lo.push_back(s.mean - s.se);
    band.hi.push_back(s.mean + s.se);
  }
  return band;
}

std::string FileSafe(const std::string& s) {
  std::string out = s;
  for (char& c : out) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') c = '_';
  }
  return out;
}

// Whether a group with `reached` of its n seeds at a budget has figures there: every seed, or
// with --partial (ReportOptions::partial) at least one.
bool Counted(size_t reached, size_t n, bool partial) {
  return reached == n || (partial && reached > 0);
}

// The seeds cell: "3", or "2 of 3" where some seeds are short of the budget (--partial).
std::string SeedsCell(size_t reached, size_t n) {
  return reached == n ? std::to_string(n) : fmt::format("{} of {}", reached, n);
}

// The seeds of a group that reached env step b.
std::vector<const Run*> AtStep(const Group& g, int64_t b) {
  std::vector<const Run*> runs;
  for (const Run* r : g.runs) {
    if (r->last_eval_step() >= static_cast<double>(b)) runs.push_back(r);
  }
  return runs;
}

// The seeds of a group that finished training episode e.
std::vector<const Run*> AtEpisode(const Group& g, size_t e) {
  std::vector<const Run*> runs;
  for (const Run* r : g.runs) {
    if (r->train_return.size() >= e) runs.push_back(r);
  }
  return runs;
}

// Each seed's value of a group at one budget, and its AUC where the axis has one (else none);
// false where the group has no figures there (Counted).
using SeedValues = std::function<bool(const Group&, std::vector<double>*, std::vector<double>*)>;

// Each seed's score and AUC at env step b.
bool ScoresAt(const Group& g, int64_t b, bool partial, std::vector<double>* scores,
              std::vector<double>* aucs) {
  const std::vector<const Run*> runs = AtStep(g, b);
  if (!Counted(runs.size(), g.runs.size(), partial)) return false;
  for (const Run* r : runs) {
    scores->push_back(ScoreAt(r->eval_step, r->eval_return, b));
    aucs->push_back(AreaUnderCurve(r->eval_step, r->eval_return, b));
  }
  return true;
}

// Each seed's training-episode average at episode e (no AUC).
bool TrainAveragesAt(const Group& g, size_t e, bool partial, std::vector<double>* values,
                     std::vector<double>*) {
  const std::vector<const Run*> runs = AtEpisode(g, e);
  if (!Counted(runs.size(), g.runs.size(), partial)) return false;
  for (const Run* r : runs) values->push_back(TrainAverageAtEpisode(*r, e));
  return true;
}

// Text for a Markdown table cell ('|' would end the cell).
std::string Cell(std::string s) {
  for (size_t at = 0; (at = s.find('|', at)) != std::string::npos; at += 2) s.replace(at, 1, "\\|");
  return s;
}

// A p-value: two decimals, or two digits of a small one.
std::string PValue(double p) {
  return p >= 0.01 || p == 0 ? fmt::format("{:.2f}", p) : fmt::format("{:.1e}", p);
}

// The grid's comparisons whose groups are runs of `task`, at one budget (`budget` names it for
// the seeds short of it) of the values `what`, with the difference of AUC where the axis has
// one (empty when there are none).
std::string ComparisonTable(const std::vector<GridComparison>& specs,
                            const std::vector<Group>& groups, const std::string& task,
                            const std::string& budget, const SeedValues& values,
                            const std::string& what, bool with_auc, bool partial) {
  const std::string auc_cell = with_auc ? " |" : "";
  // Whether `name` names a group of `env` (by its label, or the label it had before groups
  // that shared it were told apart).
  const auto in_task = [&](const std::string& name, const std::string& env) {
    return std::any_of(groups.begin(), groups.end(), [&](const Group& g) {
      return g.env == env && (g.label == name || BaseLabel(g) == name);
    });
  };
  std::string rows;
  for (const GridComparison& spec : specs) {
    const Group* side[2] = {nullptr, nullptr};
    int found[2] = {0, 0};
    std::string shared[2];  // the labels of the groups a renamed name now stands for
    for (int i = 0; i < 2; ++i) {
      const std::string& name = i == 0 ? spec.a : spec.b;
      // This task's group of that label; else this task's groups renamed from it; else a group
      // of that label in another task (named as such below).
      for (int pass = 0; pass < 3 && found[i] == 0; ++pass) {
        for (const Group& g : groups) {
          const bool match = pass == 0   ? g.label == name && g.env == task
                             : pass == 1 ? g.label != name && g.env == task && BaseLabel(g) == name
                                         : g.label == name;
          if (!match) continue;
          side[i] = &g;
          ++found[i];
          if (pass == 1) shared[i] += (shared[i].empty() ? "" : ", ") + g.label;
        }
      }
    }
    if ((side[0] == nullptr || side[0]->env != task) && (side[1] == nullptr || side[1]->env != task)) {
      continue;
    }
    // Names shared by several tasks' groups (paper_bsn=sac of Hopper and of Walker2d): a
    // comparison whose two sides are both groups of another task only, belongs to that task.
    // (The lookup above finds a side in this task whenever it has one.)
    const bool here = side[0] != nullptr && side[0]->env == task && side[1] != nullptr &&
                      side[1]->env == task;
    if (!here && std::any_of(groups.begin(), groups.end(), [&](const Group& g) {
          return g.env != task && in_task(spec.a, g.env) && in_task(spec.b, g.env);
        })) {
      continue;
    }
    std::string why;
    for (int i = 0; i < 2; ++i) {
      const std::string& name = i == 0 ? spec.a : spec.b;
      const std::string sep = why.empty() ? "" : "; ";
      if (found[i] == 0) why += sep + fmt::format("no runs of {} yet", name);
      else if (found[i] > 1 && !shared[i].empty()) {
        why += sep + fmt::format("{} names {} groups here: {}; name one", name, found[i], shared[i]);
      } else if (found[i] > 1) why += sep + fmt::format("{} names {} groups", name, found[i]);
      else if (side[i]->env != task) why += sep + fmt::format("{} is a {} group", name, side[i]->env);
    }
    std::vector<double> score[2], auc[2];
    for (int i = 0; i < 2 && why.empty(); ++i) {
      if (!values(*side[i], &score[i], &auc[i])) {
        why += fmt::format("{}{} {} {}", why.empty() ? "" : "; ", i == 0 ? spec.a : spec.b,
                           partial ? "has no seed at" : "has seeds short of", budget);
      }
    }
    if (!why.empty()) {
      rows += fmt::format("| {} | {} | | | | |{}\n", Cell(spec.label), Cell(why), auc_cell);
      continue;
    }
    const Comparison c = Compare(score[0], score[1]);
    const std::string ci = std::isnan(c.ci_lo) ? "-" : fmt::format("[{:+.0f}, {:+.0f}]", c.ci_lo, c.ci_hi);
    rows += fmt::format("| {} | {} ({}) against {} ({}) | {:+.0f} | {} | {} | {} ({}{}) |",
                        Cell(spec.label), Num(Summarize(score[0]).mean), score[0].size(),
                        Num(Summarize(score[1]).mean), score[1].size(), c.diff, ci,
                        fmt::format("{:.2f}", c.prob_a_better), PValue(c.p_value), c.splits,
                        c.exact ? " splits" : " draws");
    rows += with_auc ? fmt::format(" {:+.0f} |\n", Summarize(auc[0]).mean - Summarize(auc[1]).mean)
                     : "\n";
  }
  if (rows.empty()) return rows;
  return "\nComparisons (" + what + " a - b with its 95% Welch interval; P(a > b) over seed pairs; "
         "the two-sided permutation p of the difference" +
         (with_auc ? "; the same difference of AUC" : "") +
         "):\n\n| comparison | a (seeds) against b (seeds) | a - b | 95% CI | P(a > b) | "
         "permutation p |" + (with_auc ? " AUC a - b |\n|---|---|---|---|---|---|---|\n"
                                       : "\n|---|---|---|---|---|---|\n") +
         rows;
}

// The mean, standard error, 95% interval and IQM cells of a table row; one seed has no spread,
// so no standard error and no interval.
std::string StatsCells(const SeedStats& s) {
  return fmt::format("{} | {} | {} | {}", Num(s.mean), s.n > 1 ? Num(s.se) : "-",
                     s.n > 1 ? fmt::format("[{}, {}]", Num(s.ci_lo), Num(s.ci_hi)) : "-",
                     Num(s.iqm));
}

// The tables of `task` at training episodes: the `episodes` asked for and those of the task's
// published figures given at an episode, each shown when some group has every seed there.
std::string EpisodeTables(const std::string& task, const std::vector<const Group*>& tg,
                          const std::vector<Group>& groups, const std::vector<GridReference>& refs,
                          const std::vector<GridComparison>& comparisons,
                          const std::vector<int64_t>& episodes, bool partial) {
  std::set<int64_t> budgets(episodes.begin(), episodes.end());
  for (const auto& r : refs) {
    if (r.env == task && r.episodes > 0) budgets.insert(r.episodes);
  }
  std::string md;
  for (const int64_t e64 : budgets) {
    const size_t e = static_cast<size_t>(e64);
    std::string rows;
    bool any = false;
    for (const Group* g : tg) {
      std::vector<double> values, steps;
      const std::vector<const Run*> reached = AtEpisode(*g, e);
      if (!TrainAveragesAt(*g, e, partial, &values, nullptr)) {
        rows += fmt::format("| {} | {} | incomplete: {} of {} seeds reached episode {} | | | | |\n",
                            g->label, g->runs.size(), reached.size(), g->runs.size(), e);
        continue;
      }
      any = true;
      for (const Run* r : reached) steps.push_back(r->train_episode_step[e - 1]);
      const SeedStats s = Summarize(values);
      rows += fmt::format("| {} | {} | {} | {} |\n", g->label,
                          SeedsCell(reached.size(), g->runs.size()), StatsCells(s),
                          Num(Summarize(steps).mean));
    }
    if (!any) {
      md += fmt::format("\nNo group has {} seed at training episode {} yet.\n",
                        partial ? "a" : "every", e);
      continue;
    }
    for (const auto& r : refs) {
      if (r.env == task && r.episodes == e64) {
        rows += fmt::format("| published: {} | | {} | | | | |\n", Cell(r.label), Num(r.value));
      }
    }
    md += fmt::format("\n### Training episode {} (the paper's axis)\n\n", e);
    md += "| group | seeds | train avg (episodes " + std::to_string(e > 100 ? e - 99 : 1) + "-" +
          std::to_string(e) + ") | SE | 95% CI | IQM | env steps |\n|---|---|---|---|---|---|---|\n" +
          rows;
    md += ComparisonTable(
        comparisons, groups, task, fmt::format("episode {}", e),
        [e, partial](const Group& g, std::vector<double>* v, std::vector<double>* a) {
          return TrainAveragesAt(g, e, partial, v, a);
        },
        "training-episode average", false, partial);
  }
  return md;
}

}  // namespace

SeedStats Summarize(const std::vector<double>& values) {
  SeedStats s;
  s.n = static_cast<int>(values.size());
  if (s.n == 0) return s;
  for (double v : values) s.mean += v;
  s.mean /= s.n;
  if (s.n > 1) {
    double var = 0;
    for (double v : values) var += (v - s.mean) * (v - s.mean);
    s.se = std::sqrt(var / (s.n - 1)) / std::sqrt(static_cast<double>(s.n));
  }
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  const int cut = static_cast<int>(0.25 * s.n);  // scipy.stats.trim_mean(values, 0.25)
  double mid = 0;
  for (int i = cut; i < s.n - cut; ++i) mid += sorted[i];
  s.iqm = mid / (s.n - 2 * cut);
  const double half = s.n > 1 ? StudentT975(s.n - 1) * s.se : 0.0;
  s.ci_lo = s.mean - half;
  s.ci_hi = s.mean + half;
  return s;
}

double StudentT975(int df) {
  if (df < 1) throw std::invalid_argument("Student t: degrees of freedom must be >= 1");
  // scipy.stats.t.ppf(0.975, df) for df 1-30.
  static constexpr double kTable[30] = {
      12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004,
      2.262157,  2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905,
      2.109816,  2.100922, 2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899,
      2.059539,  2.055529, 2.051831, 2.048407, 2.045230, 2.042272};
  if (df <= 30) return kTable[df - 1];
  // Beyond, the Cornish-Fisher expansion about the normal quantile (error below 1e-5).
  const double z = 1.959963985, n = df, z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4 * n) + (5 * z5 + 16 * z3 + 3 * z) / (96 * n * n) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * n * n * n);
}

Comparison Compare(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.empty() || b.empty()) throw std::invalid_argument("compare: a group has no values");
  const SeedStats sa = Summarize(a), sb = Summarize(b);
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  Comparison c;
  c.diff = sa.mean - sb.mean;
  if (a.size() > 1 && b.size() > 1) {
    const double qa = sa.se * sa.se, qb = sb.se * sb.se;  // va / na, vb / nb
    const double se = std::sqrt(qa + qb);
    double half = 0;
    if (se > 0) {
      const double df = (qa + qb) * (qa + qb) / (qa * qa / (na - 1) + qb * qb / (nb - 1));
      half = StudentT975(std::max(1, static_cast<int>(std::floor(df)))) * se;
    }
    c.ci_lo = c.diff - half;
    c.ci_hi = c.diff + half;
  } else {
    c.ci_lo = c.ci_hi = NAN;
  }
  double wins = 0;
  for (double x : a) {
    for (double y : b) wins += x > y ? 1.0 : x == y ? 0.5 : 0.0;
  }
  c.prob_a_better = wins / (na * nb);

  // Permutation test on the pooled values: only the sum of group a's values varies.
  std::vector<double> pooled = a;
  pooled.insert(pooled.end(), b.begin(), b.end());
  const int n = static_cast<int>(pooled.size()), k = static_cast<int>(a.size());
  const double total = std::accumulate(pooled.begin(), pooled.end(), 0.0);
  double scale = 0;
  for (double v : pooled) scale = std::max(scale, std::abs(v));
  const double observed = std::abs(c.diff), tolerance = 1e-9 * (observed + scale);
  const auto extreme = [&](double sum_a) {
    return std::abs(sum_a / na - (total - sum_a) / nb) >= observed - tolerance;
  };
  double count = 1;  // C(n, k), stopping once past the exact limit
  for (int i = 1; i <= k && count <= static_cast<double>(kExactSplits); ++i) {
    count = count * (n - k + i) / i;
  }
  int64_t hits = 0;
  if (count <= static_cast<double>(kExactSplits)) {
    std::vector<int> pick(k);
    std::iota(pick.begin(), pick.end(), 0);
    while (true) {
      double sum = 0;
      for (int i : pick) sum += pooled[i];
      hits += extreme(sum);
      ++c.splits;
      int i = k - 1;
      while (i >= 0 && pick[i] == n - k + i) --i;
      if (i < 0) break;
      ++pick[i];
      for (int j = i + 1; j < k; ++j) pick[j] = pick[j - 1] + 1;
    }
    c.p_value = static_cast<double>(hits) / static_cast<double>(c.splits);
  } else {
    c.exact = false;
    // Our own draw of k of the n values (a partial Fisher-Yates shuffle on mt19937_64, whose
    // output the standard fixes; std::shuffle's use of it is the library's choice).
    std::mt19937_64 rng(20261224);
    std::vector<double> shuffled = pooled;
    for (c.splits = 0; c.splits < kExactSplits; ++c.splits) {
      double sum = 0;
      for (int i = 0; i < k; ++i) {
        const int j = i + static_cast<int>(rng() % static_cast<uint64_t>(n - i));
        std::swap(shuffled[i], shuffled[j]);
        sum += shuffled[i];
      }
      hits += extreme(sum);
    }
    c.p_value = static_cast<double>(hits + 1) / static_cast<double>(c.splits + 1);
  }
  return c;
}

std::string ReportCommand(const ReportOptions& o) {
  std::string cmd = "bsac report";
  for (const std::string& d : o.dirs) cmd += " " + d;
  if (!o.out.empty()) cmd += " --out " + o.out;
  for (const std::string& g : o.grids) cmd += " --grid " + g;
  if (!o.budgets.empty()) {
    cmd += " --budgets";
    for (int64_t b : o.budgets) cmd += fmt::format(" {}", b);
  }
  if (!o.episodes.empty()) {
    cmd += " --episodes";
    for (int64_t e : o.episodes) cmd += fmt::format(" {}", e);
  }
  if (o.partial) cmd += " --partial";
  return cmd;
}

double ScoreAt(const std::vector<double>& steps, const std::vector<double>& returns,
               int64_t budget) {
  std::vector<double> upto;
  for (size_t i = 0; i < steps.size(); ++i) {
    if (steps[i] <= static_cast<double>(budget)) upto.push_back(returns[i]);
  }
  if (upto.empty()) return NAN;
  const size_t from = upto.size() > 5 ? upto.size() - 5 : 0;
  double s = 0;
  for (size_t i = from; i < upto.size(); ++i) s += upto[i];
  return s / static_cast<double>(upto.size() - from);
}

double AreaUnderCurve(const std::vector<double>& steps, const std::vector<double>& returns,
                      int64_t budget) {
  if (steps.empty() || budget <= 0) return NAN;
  double area = 0, x0 = 0, y0 = returns[0];
  for (size_t i = 0; i < steps.size() && steps[i] <= static_cast<double>(budget); ++i) {
    area += (steps[i] - x0) * (returns[i] + y0) / 2;
    x0 = steps[i];
    y0 = returns[i];
  }
  area += (static_cast<double>(budget) - x0) * y0;  // the last value held to the budget
  return area / static_cast<double>(budget);
}

std::string WriteReport(const ReportOptions& o) {
  if (o.dirs.empty()) throw std::runtime_error("report: no folder of runs given");
  const fs::path out = o.out.empty() ? fs::path(o.dirs.front()) / "report" : fs::path(o.out);
  std::vector<Run> runs;
  // The same run twice (its settings and seed; a copy, or a record beside its run folder) would
  // count as two seeds of its group.
  std::map<std::pair<std::string, uint64_t>, fs::path> seen;
  std::vector<std::string> empty;  // folders given that hold no run yet
  for (size_t i = 0; i < o.dirs.size(); ++i) {
    const std::string& d = o.dirs[i];
    for (size_t j = 0; j < i; ++j) {
      std::error_code ec;
      if (fs::equivalent(o.dirs[j], d, ec)) {
        throw std::runtime_error("report: " + d + " is given twice (also as " + o.dirs[j] + ")");
      }
    }
    std::vector<fs::path> folders;
    for (const auto& e : fs::directory_iterator(d)) {
      if (e.is_directory() && fs::exists(e.path() / "config.toml") &&
          fs::exists(e.path() / "metrics.csv")) {
        folders.push_back(e.path());
      }
    }
    // One folder of several may be a sweep that has not started: the report is of the others.
    if (folders.empty()) {
      empty.push_back(d);
      continue;
    }
    std::sort(folders.begin(), folders.end());
    for (const auto& f : folders) {
      Run r;
      r.name = f.filename().string();
      r.folder = f;
      ApplyToml(ReadText(f / "config.toml"), (f / "config.toml").string(), r.config);
      const auto [it, fresh] = seen.emplace(std::pair(ResultIdentity(r.config), r.config.seed), f);
      if (!fresh) {
        throw std::runtime_error("report: " + it->second.string() + " and " + f.string() +
                                 " are the same run (the same settings and seed); report their "
                                 "folders separately, or leave one out");
      }
      ReadRun(f / "metrics.csv", r);
      r.ran_on = RanOn(f / "sessions.toml");
      runs.push_back(std::move(r));
    }
  }
  const std::string none_in = fmt::format("{} {} no run folders", fmt::join(empty, ", "),
                                          empty.size() == 1 ? "holds" : "hold");
  if (runs.empty()) {
    throw std::runtime_error(none_in + " (folders with config.toml and metrics.csv)");
  }
  std::vector<GridReference> refs;
  std::vector<GridComparison> comparisons;
  std::vector<fs::path> grid_paths;
  for (const std::string& g : o.grids) {
    if (!fs::exists(g)) throw std::runtime_error("report: --grid " + g + " does not exist");
    grid_paths.emplace_back(g);
  }
  if (o.grids.empty()) {
    for (const std::string& d : o.dirs) {
      if (fs::exists(fs::path(d) / "grid.toml")) grid_paths.push_back(fs::path(d) / "grid.toml");
    }
  }
  for (const fs::path& grid_path : grid_paths) {
    toml::table grid;
    try {
      grid = toml::parse(ReadText(grid_path), grid_path.string());
    } catch (const toml::parse_error& e) {
      throw std::runtime_error(fmt::format("{}: TOML error at line {}: {}", grid_path.string(),
                                           e.source().begin.line, e.description()));
    }
    std::vector<std::string> errors;
    // A table given by two files (a sweep's grid and the repository's copy) counts once.
    for (GridComparison& c : ReadComparisons(grid, grid_path.string() + ": ", errors)) {
      if (std::none_of(comparisons.begin(), comparisons.end(),
                       [&](const GridComparison& x) { return x.a == c.a && x.b == c.b; })) {
        comparisons.push_back(std::move(c));
      }
    }
    for (GridReference& r : ReadReferences(grid, grid_path.string() + ": ", errors)) {
      if (std::none_of(refs.begin(), refs.end(), [&](const GridReference& x) {
            return x.env == r.env && x.label == r.label && x.metric == r.metric &&
                   x.steps == r.steps && x.episodes == r.episodes && x.value == r.value;
          })) {
        refs.push_back(std::move(r));
      }
    }
    if (!errors.empty()) throw std::runtime_error(errors.front());
  }

  // Groups: runs whose settings differ only in the seed.
  std::vector<Group> groups;
  std::map<std::string, size_t> by_identity;
  for (const Run& r : runs) {
    const std::string id = ResultIdentity(r.config);
    auto it = by_identity.find(id);
    if (it == by_identity.end()) {
      it = by_identity.emplace(id, groups.size()).first;
      groups.push_back({WithoutSeed(r.name), r.config.env, {}});
    }
    groups[it->second].runs.push_back(&r);
  }
  // Groups of other settings under one label in one task (two sweeps' "paper_bsn=sac" at other
  // budgets, or folders named alike by hand) are told apart by the folder of their first run as
  // given, or by that run's folder where they share it; a label that still repeats gets a
  // number. Comparisons name them so.
  std::map<std::pair<std::string, std::string>, std::vector<Group*>> same_label;
  for (Group& g : groups) same_label[{g.env, g.label}].push_back(&g);
  for (auto& [key, clash] : same_label) {
    if (clash.size() < 2) continue;
    std::set<fs::path> parents;
    for (const Group* g : clash) parents.insert(g->runs.front()->folder.parent_path());
    for (Group* g : clash) {
      const fs::path& first = g->runs.front()->folder;
      g->label += " (" +
                  (parents.size() == clash.size() ? first.parent_path() : first).string() + ")";
    }
  }
  std::map<std::pair<std::string, std::string>, int> uses;
  for (Group& g : groups) {
    const int n = ++uses[{g.env, g.label}];
    if (n > 1) g.label += fmt::format(" [{}]", n);
  }
  std::vector<std::string> tasks;
  for (const auto& g : groups) {
    if (std::find(tasks.begin(), tasks.end(), g.env) == tasks.end()) tasks.push_back(g.env);
  }
  std::set<int64_t> budgets(o.budgets.begin(), o.budgets.end());
  if (budgets.empty()) {
    budgets = {100000, 300000, 1000000, 3000000};
    for (const Run& r : runs) budgets.insert(r.config.steps);
  }

  fs::create_directories(out);
  std::string title;
  for (const std::string& d : o.dirs) title += (title.empty() ? "" : ", ") + d;
  std::string md = "# Report: " + title + "\n\n";
  md += fmt::format("{} runs in {} groups (runs whose settings differ only in the seed). Made by "
                    "`{}`.\n\n",
                    runs.size(), groups.size(), ReportCommand(o));
  md += "Per seed, the **score** at a budget is the mean of its last 5 deterministic evaluations "
        "at or before it; the columns are over seeds: mean, standard error, the 95% Student t "
        "interval of the mean (mean -+ t(0.975, n-1) SE; a 3-seed interval is 4.3 SE wide on "
        "each side), the interquartile mean (scipy's trim_mean 0.25: the mean of the middle "
        "half of 4 or more seeds, the plain mean of fewer), the **AUC** (the mean evaluation "
        "return over [0, budget]: the area under the curve divided by the budget), the paper's "
        "metric (the average of the last 100 training-episode returns, stochastic actions), "
        "wall hours per run, CPU hours per run (the training loop's CPU time, every thread: the "
        "compute a run cost, which a paused or crowded run's wall time overstates; '-' where an "
        "engine before it ran part of a run) and env steps per CPU second (per wall second where "
        "the CPU time is missing, marked 'wall'). " +
        std::string(o.partial
                        ? "Made with `--partial`: a group with seeds short of a budget is "
                          "summarised over those that reached it, and its seeds column says how "
                          "many of how many (comparisons likewise): figures of the runs so far, "
                          "not yet the grid's. "
                        : "A group shows figures at a budget only when every seed reached it; "
                          "otherwise it says how many did. ") +
        "A published figure is "
        "compared with ours of the same kind: `eval` with the score, `train` with the "
        "training-episode average, `max-eval` (the best evaluation of the mean curve, as the "
        "TD3 paper's table) with the best mean over seeds of our evaluations up to the "
        "budget. The grid's comparisons set two groups side by side at each budget: the "
        "difference of their mean scores with its 95% Welch interval, the probability that a "
        "seed of the first beats a seed of the second, and the two-sided permutation p-value of "
        "the difference (exact over every relabelling of the seeds; with 5 seeds a side the "
        "smallest is 2/252 = 0.008, with 3 a side 0.10). At a **training episode** E (the "
        "paper's axis: `--episodes`, and published figures given at an episode), a seed's figure "
        "is the average of its training-episode returns E-99 to E, and 'env steps' is the mean "
        "over seeds of the steps their first E episodes took. The pictures show the mean and one "
        "standard error on either side.\n";
  for (const auto& task : tasks) {
    md += "\n## " + task + "\n";
    std::vector<const Group*> tg;
    for (const auto& g : groups) {
      if (g.env == task) tg.push_back(&g);
    }
    std::set<int64_t> tabulated;
    for (int64_t b : budgets) {
      bool any = false;
      for (const Group* g : tg) {
        any = any || Counted(AtStep(*g, b).size(), g->runs.size(), o.partial);
      }
      if (!any) continue;
      tabulated.insert(b);
      // Every published figure at this budget (SAC's and TD3's at 1M, say), two columns each.
      std::vector<const GridReference*> at;
      for (const auto& r : refs) {
        if (r.env == task && r.steps == b) at.push_back(&r);
      }
      md += "\n### " + Steps(b) + " env steps\n\n";
      md += "| group | seeds | mean | SE | 95% CI | IQM | AUC | train avg (last 100) | wall h / run "
            "| CPU h / run | env steps / CPU s |";
      std::string rule = "|---|---|---|---|---|---|---|---|---|---|---|", empty;
      for (const GridReference* ref : at) {
        md += fmt::format(" published ({}; {}) | ours - published |", Cell(ref->label),
                          ref->metric);
        rule += "---|---|";
        empty += " | |";
      }
      md += "\n" + rule + "\n";
      for (const Group* g : tg) {
        std::vector<double> scores, aucs, trains, walls, cpus;
        const std::vector<const Run*> reached = AtStep(*g, b);
        if (!Counted(reached.size(), g->runs.size(), o.partial)) {
          md += fmt::format("| {} | {} | incomplete: {} of {} seeds reached {} | | | | | | | | |{}\n",
                            g->label, g->runs.size(), reached.size(), g->runs.size(), Steps(b),
                            empty);
          continue;
        }
        for (const Run* r : reached) {
          scores.push_back(ScoreAt(r->eval_step, r->eval_return, b));
          aucs.push_back(AreaUnderCurve(r->eval_step, r->eval_return, b));
          trains.push_back(TrainAverageAt(*r, b));
          walls.push_back(At(*r, r->row_wall, b, 0.0));
          cpus.push_back(At(*r, r->row_cpu, b, NAN));  // NaN in files without cpu_seconds
        }
        const SeedStats s = Summarize(scores);
        double auc = 0, train = 0, wall = 0, cpu = 0;  // cpu: NaN when a seed lacks it
        for (size_t i = 0; i < scores.size(); ++i) {
          auc += aucs[i] / scores.size();
          train += trains[i] / scores.size();
          wall += walls[i] / scores.size();
          cpu += cpus[i] / scores.size();
        }
        // Env steps per CPU second, or per wall second (marked) where a seed lacks its CPU time.
        const double steps = static_cast<double>(b);
        const std::string rate = std::isfinite(cpu)
                                     ? fmt::format("{:.0f}", cpu > 0 ? steps / cpu : 0.0)
                                     : fmt::format("{:.0f} wall", wall > 0 ? steps / wall : 0.0);
        md += fmt::format("| {} | {} | {} | {} | {} | {:.2f} | {} | {} |", g->label,
                          SeedsCell(reached.size(), g->runs.size()), StatsCells(s), Num(auc),
                          Num(train), wall / 3600, Hours(cpu), rate);
        for (const GridReference* ref : at) {
          const double ours = ref->metric == "train"      ? train
                              : ref->metric == "max-eval" ? MaxMeanEval(reached, b)
                                                          : s.mean;
          md += fmt::format(" {} | {:+.0f} ({}) |", Num(ref->value), ours - ref->value, Num(ours));
        }
        md += "\n";
      }
      md += ComparisonTable(
          comparisons, groups, task, Steps(b),
          [b, &o](const Group& g, std::vector<double>* v, std::vector<double>* a) {
            return ScoresAt(g, b, o.partial, v, a);
          },
          "score", true, o.partial);
    }
    // Published figures at budgets without a table here (the 1M figures beside 300k runs): listed,
    // so that a report of shorter runs still shows where the published runs ended.
    std::string beyond;
    for (const auto& r : refs) {
      if (r.env == task && r.steps > 0 && tabulated.count(r.steps) == 0) {
        beyond += fmt::format("| {} | {} | {} | {} |\n", Cell(r.label), r.metric, Steps(r.steps),
                              Num(r.value));
      }
    }
    if (!beyond.empty()) {
      md += "\n### Published figures at budgets not tabulated here\n\n"
            "| published | metric | env steps | return |\n|---|---|---|---|\n" + beyond;
    }
    md += EpisodeTables(task, tg, groups, refs, comparisons, o.episodes, o.partial);
    // Pictures.
    std::vector<Band> eval, train;
    for (const Group* g : tg) {
      const std::string label = fmt::format("{} ({} seeds)", g->label, g->runs.size());
      eval.push_back(EvalBand(*g, label));
      train.push_back(TrainBand(*g, label));
    }
    // Published figures at training episodes, one mark per figure, a line per label.
    const size_t ours = train.size();
    std::vector<const GridReference*> at_episodes;
    for (const auto& r : refs) {
      if (r.env == task && r.episodes > 0) at_episodes.push_back(&r);
    }
    std::stable_sort(at_episodes.begin(), at_episodes.end(),
                     [](const auto* a, const auto* b) { return a->episodes < b->episodes; });
    for (const GridReference* ref : at_episodes) {
      const GridReference& r = *ref;
      auto it = std::find_if(train.begin() + ours, train.end(),
                             [&](const Band& b) { return b.label == r.label; });
      if (it == train.end()) {
        train.push_back({r.label, {}, {}, {}, {}, true});
        it = train.end() - 1;
      }
      it->x.push_back(static_cast<double>(r.episodes));
      it->mean.push_back(r.value);
      it->lo.push_back(r.value);
      it->hi.push_back(r.value);
    }
    // A picture needs points: runs stopped before their first evaluation or their first
    // finished episode get a line saying so instead.
    const auto any_points = [](const std::vector<Band>& bands) {
      return std::any_of(bands.begin(), bands.end(),
                         [](const Band& b) { return !b.points && !b.x.empty(); });
    };
    const std::string base = FileSafe(task);
    // `kind` names the file (<task>-<kind>.png), `name` the picture, `none` what it lacks.
    const auto picture = [&](const std::vector<Band>& bands, const std::string& title,
                             const std::string& xlabel, const std::string& kind,
                             const std::string& name, const std::string& none) {
      if (!any_points(bands)) {
        md += "\nNo " + none + " recorded yet: no " + name + " picture.\n";
        return;
      }
      PlotBands(bands, title, xlabel, (out / (base + "-" + kind + ".png")).string());
      md += fmt::format("\n![{} {}]({}-{}.png)\n", task, name, base, kind);
    };
    picture(eval, task + ": evaluation return (deterministic), mean +- 1 SE over seeds",
            "environment steps", "eval", "evaluation", "evaluations");
    picture(train, task + ": average of the last 100 training-episode returns, mean +- 1 SE",
            "training episodes", "train", "training", "training episodes");
  }
  // Comparisons with neither group here belong to no task section: name them, so that a typo
  // in both names (or a grid of another folder) does not vanish.
  std::string unmatched;
  for (const GridComparison& spec : comparisons) {
    bool any = false;
    for (const Group& g : groups) {
      const std::string base = BaseLabel(g);
      any = any || g.label == spec.a || g.label == spec.b || base == spec.a || base == spec.b;
    }
    if (!any) unmatched += fmt::format("- {}: no runs of {} or of {}\n", spec.label, spec.a, spec.b);
  }
  if (!unmatched.empty()) {
    md += "\n## Comparisons that match no group here\n\n" + unmatched;
  }
  if (!empty.empty()) md += "\n" + none_in + " yet.\n";
  md += "\n## Runs\n\nRan on: the CPU, kernel set / OpenBLAS core and commit of each start and "
        "resume (the run's sessions.toml); runs under other kernels are equally valid seeds, not "
        "bit-identical ones, and their wall hours are not comparable.\n\n"
        "| run | task | last evaluation step | planned steps | wall h | CPU h | ran on |\n"
        "|---|---|---|---|---|---|---|\n";
  for (const Run& r : runs) {
    md += fmt::format("| {} | {} | {:.0f} | {} | {:.2f} | {} | {} |\n", r.name, r.config.env,
                      r.last_eval_step(), r.config.steps,
                      r.row_wall.empty() ? 0.0 : r.row_wall.back() / 3600,
                      Hours(r.row_cpu.empty() ? NAN : r.row_cpu.back()),
                      r.ran_on);
  }
  const fs::path report = out / "report.md";
  std::ofstream(report) << md;
  return report.string();
}

}  // namespace bsac::engine
