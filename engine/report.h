// `bsac report`: tables and pictures over the runs of sweep folders (or any folders of run
// folders), with statistics over seeds.
//
// Data flow: DIR/*/config.toml + metrics.csv -> groups (runs whose settings differ only in the
// seed) -> per task and budget: each seed's score, then mean, standard error, a 95% Student t
// interval, the interquartile mean, the area under the evaluation curve, wall time and env
// steps/s -> report.md, and per task two pictures (evaluation return against env steps; the
// average of the last 100 training-episode returns against episodes, the paper's metric).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace bsac::engine {

// Statistics of one value per seed.
struct SeedStats {
  int n = 0;
  double mean = 0, se = 0;       // se: sample standard deviation / sqrt(n), 0 for one seed
  // 95% Student t interval of the mean, mean -+ t(0.975, n - 1) se (the mean for one seed). A
  // percentile bootstrap is not used: with 3 seeds its 95% interval is the seeds' range, which
  // covers the mean about 75% of the time.
  double ci_lo = 0, ci_hi = 0;
  double iqm = 0;                // interquartile mean (scipy trim_mean 0.25; for n < 4 the mean)
};
SeedStats Summarize(const std::vector<double>& values);
// t(0.975, df): the two-sided 95% quantile of Student's t with df >= 1 degrees of freedom.
double StudentT975(int df);

// Two groups' per-seed values (scores) compared: how far apart, and how sure.
struct Comparison {
  double diff = 0;                  // mean(a) - mean(b)
  // 95% Welch interval of the difference: diff -+ t(0.975, floor(df)) sqrt(va/na + vb/nb), df by
  // Welch-Satterthwaite (floored: a little wider than scipy's fractional df). NaN when a group
  // has one seed.
  double ci_lo = 0, ci_hi = 0;
  // P(a > b), the probability of improvement (Agarwal et al. 2021): the fraction of seed pairs
  // (i, j) with a_i > b_j, ties counted half; the Mann-Whitney U over na nb.
  double prob_a_better = 0;
  // Two-sided permutation test of the difference of means: the fraction of the relabelings of
  // the na + nb values into groups of na and nb whose |difference| is at least the observed one
  // (the observed labelling included). Exact up to kExactSplits relabelings; beyond, that many
  // drawn with a fixed seed, p = (hits + 1) / (draws + 1).
  double p_value = 1;
  int64_t splits = 0;               // relabelings counted
  bool exact = true;
};
inline constexpr int64_t kExactSplits = 1000000;
// Throws std::invalid_argument when a group is empty.
Comparison Compare(const std::vector<double>& a, const std::vector<double>& b);

// A run folder's name without its seed: "paper_bsn=sac_seed=3" -> "paper_bsn=sac", "x-s2" -> "x".
std::string WithoutSeed(const std::string& name);

// A seed's score at budget B: the mean of its last (up to) 5 evaluations at steps <= B.
double ScoreAt(const std::vector<double>& steps, const std::vector<double>& returns,
               int64_t budget);
// Area under the evaluation curve on [0, B] divided by B (trapezoids from (0, first return)):
// the mean return over training, which rewards learning early.
double AreaUnderCurve(const std::vector<double>& steps, const std::vector<double>& returns,
                      int64_t budget);

struct ReportOptions {
  // Folders of run folders (sweeps' --out), one or more: their runs are reported together, so
  // that groups of different sweeps can be compared. The same run (settings and seed) in two of
  // them, or a folder given twice, is an error.
  std::vector<std::string> dirs;
  std::string out;                  // report folder (default: the first DIR/report)
  std::vector<int64_t> budgets;     // empty: 100k, 300k, 1M, 3M and every run's last step
  // Training-episode budgets (the paper's axis), besides those of published figures given at an
  // episode.
  std::vector<int64_t> episodes;
  // Files of [[reference]] and [[comparison]] tables (grid files); empty: each DIR/grid.toml
  // there is. A reference or comparison given by several of them counts once.
  std::vector<std::string> grids;
  // A group with seeds short of a budget is summarised over the seeds that reached it (at least
  // one), its seeds column saying how many of how many, and so are the comparisons: a look at a
  // grid still running. Off: such a group says it is incomplete.
  bool partial = false;
};
// The command that makes this report again, for its "Made by" line.
std::string ReportCommand(const ReportOptions& options);

// Writes report.md and the pictures into options.out; returns the path of report.md. Throws
// std::runtime_error when the folder holds no runs.
std::string WriteReport(const ReportOptions& options);

}  // namespace bsac::engine
