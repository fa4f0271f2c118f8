#include "engine/report.h"

#include <gtest/gtest.h>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <utility>
#include <sstream>
#include <tuple>

#include "engine/config.h"
#include "engine/plot.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;

TEST(Summarize, HandComputedMeanErrorAndIqm) {
  const SeedStats s = Summarize({1, 2, 3, 4});
  EXPECT_EQ(s.n, 4);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  // Sample std sqrt(5/3), over sqrt(4).
  EXPECT_NEAR(s.se, std::sqrt(5.0 / 3.0) / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.iqm, 2.5);  // the middle two
  // The interquartile mean ignores the outlying seeds: of 5 values the middle 3.
  EXPECT_DOUBLE_EQ(Summarize({0, 10, 20, 30, 1000}).iqm, 20.0);
  // 95% t interval: 2.5 -+ t(0.975, 3) se, t(0.975, 3) = 3.182446 (tables).
  EXPECT_NEAR(s.ci_lo, 2.5 - 3.182446 * std::sqrt(5.0 / 3.0) / 2.0, 1e-5);
  EXPECT_NEAR(s.ci_hi, 2.5 + 3.182446 * std::sqrt(5.0 / 3.0) / 2.0, 1e-5);
  // A constant has a zero-width interval; one seed has no standard error.
  const SeedStats c = Summarize({7, 7, 7});
  EXPECT_DOUBLE_EQ(c.ci_lo, 7.0);
  EXPECT_DOUBLE_EQ(c.ci_hi, 7.0);
  EXPECT_DOUBLE_EQ(Summarize({5}).se, 0.0);
}

// Student t quantiles against published tables (df 1, 2, 30) and the normal limit; df 31 and
// 120 from the expansion against the tables' 2.0395 and 1.9799.
TEST(Summarize, StudentQuantilesMatchTheTables) {
  EXPECT_NEAR(StudentT975(1), 12.7062, 1e-4);
  EXPECT_NEAR(StudentT975(2), 4.3027, 1e-4);
  EXPECT_NEAR(StudentT975(30), 2.0423, 1e-4);
  EXPECT_NEAR(StudentT975(31), 2.0395, 1e-4);
  EXPECT_NEAR(StudentT975(120), 1.9799, 1e-4);
  EXPECT_NEAR(StudentT975(1000000), 1.959964, 1e-5);
  EXPECT_THROW(StudentT975(0), std::invalid_argument);
  // Three seeds: the interval is not the seeds' range (a percentile bootstrap's would be).
  const SeedStats s = Summarize({5090.63, 3870.91, 1738.32});
  EXPECT_LT(s.ci_lo, 1738.32 - 1000);
  EXPECT_GT(s.ci_hi, 5090.63 + 1000);
}

TEST(ScoreAt, MeanOfTheLastFiveEvaluationsWithinTheBudget) {
  const std::vector<double> steps = {5000, 10000, 15000, 20000, 25000, 30000, 35000, 40000};
  const std::vector<double> ret = {1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_DOUBLE_EQ(ScoreAt(steps, ret, 30000), 4.0);  // 2..6
  EXPECT_DOUBLE_EQ(ScoreAt(steps, ret, 12000), 1.5);  // only two
  EXPECT_TRUE(std::isnan(ScoreAt(steps, ret, 1000)));
}

TEST(AreaUnderCurve, TrapezoidsFromZeroHeldToTheBudget) {
  // 0..10 at 1, 10..20 from 1 to 3, 20..30 held at 3: (10 + 20 + 30) / 30.
  EXPECT_DOUBLE_EQ(AreaUnderCurve({10, 20}, {1, 3}, 30), 2.0);
}

// Hand-computed: a = {1, 2, 3}, b = {4, 5, 6}. Welch: se = sqrt(1/3 + 1/3), df = 4, t = 2.776445;
// of the C(6, 3) = 20 relabelings only the observed one and its mirror reach |diff| = 3.
TEST(Compare, HandComputedIntervalProbabilityAndPermutationP) {
  const Comparison c = Compare({1, 2, 3}, {4, 5, 6});
  EXPECT_DOUBLE_EQ(c.diff, -3.0);
  EXPECT_NEAR(c.ci_lo, -3.0 - 2.776445 * std::sqrt(2.0 / 3.0), 1e-5);
  EXPECT_NEAR(c.ci_hi, -3.0 + 2.776445 * std::sqrt(2.0 / 3.0), 1e-5);
  EXPECT_DOUBLE_EQ(c.prob_a_better, 0.0);
  EXPECT_EQ(c.splits, 20);
  EXPECT_TRUE(c.exact);
  EXPECT_DOUBLE_EQ(c.p_value, 0.1);
  // Overlapping groups: a = {1, 5}, b = {2, 3, 4}: pairs won 1 of 6 for 1, 3 of 6 for 5.
  // Differences of the 10 splits (a's sum s, diff s/2 - (15-s)/3): |diff| >= |3 - 3| = 0 always.
  const Comparison o = Compare({1, 5}, {2, 3, 4});
  EXPECT_DOUBLE_EQ(o.prob_a_better, 0.5);
  EXPECT_DOUBLE_EQ(o.p_value, 1.0);
  EXPECT_EQ(o.splits, 10);
  // Unequal variances: va = 0.5, vb = 4 (na = 2, nb = 3): q = 0.25, 1.3333, df = 2.5069 / 0.9514
  // = 2.63 -> 2, t = 4.302653.
  const Comparison w = Compare({10, 11}, {2, 4, 6});
  EXPECT_DOUBLE_EQ(w.diff, 6.5);
  const double se = std::sqrt(0.25 + 4.0 / 3.0);
  EXPECT_NEAR(w.ci_hi - w.diff, 4.302653 * se, 1e-5);
  EXPECT_DOUBLE_EQ(w.prob_a_better, 1.0);
  // Of C(5, 2) = 10 relabelings only the observed one reaches 6.5 (the far end: 3 - 9 = -6).
  EXPECT_DOUBLE_EQ(w.p_value, 0.1);
  // Ties count half; one seed has no interval.
  const Comparison t = Compare({3}, {3, 1});
  EXPECT_DOUBLE_EQ(t.prob_a_better, 0.75);
  EXPECT_TRUE(std::isnan(t.ci_lo));
  EXPECT_THROW(Compare({}, {1}), std::invalid_argument);
}

// Beyond kExactSplits relabelings the test samples them (fixed seed): two clearly separated
// groups of 15 give a p near its floor 1 / (draws + 1), and the same call gives the same p.
TEST(Compare, ManySeedsAreSampledReproducibly) {
  std::vector<double> a, b;
  for (int i = 0; i < 15; ++i) {
    a.push_back(100 + i);
    b.push_back(i);
  }
  const Comparison c = Compare(a, b);
  EXPECT_FALSE(c.exact);
  EXPECT_EQ(c.splits, kExactSplits);
  EXPECT_LT(c.p_value, 1e-5);
  EXPECT_EQ(Compare(a, b).p_value, c.p_value);
}

// A run folder `name` under `dir` (config.toml of `bsn`, `seed`, `steps`, `env`); returns its
// metrics.csv, open for the test's rows.
std::ofstream TaskRun(const fs::path& dir, const std::string& name, const std::string& bsn,
                      uint64_t seed, int64_t steps, const std::string& env = "Hopper-v2") {
  const fs::path run = dir / name;
  fs::create_directories(run);
  RunConfig c;
  c.env = env;
  c.seed = seed;
  c.steps = steps;
  c.out = run.string();
  c.Set("bsn", bsn);
  std::ofstream(run / "config.toml") << ToToml(c);
  return std::ofstream(run / "metrics.csv");
}

// The compute columns: CPU hours and env steps per CPU second where every seed's metrics have
// cpu_seconds; where one lacks them, '-' and the rate per wall second, marked.
TEST(Report, CpuHoursWhereEveryRunCountedThem) {
  const fs::path dir = fs::path(::testing::TempDir()) / "report_cpu";
  fs::remove_all(dir);
  const auto make = [&](const std::string& name, const std::string& bsn, uint64_t seed,
                        const std::vector<std::string>& cpu) {
    std::ofstream m = TaskRun(dir, name, bsn, seed, 10000);
    m << "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max,updates_per_s,"
         "env_steps_per_s" << (cpu.empty() ? "" : ",cpu_seconds") << "\n";
    for (int e = 1; e <= 2; ++e) {
      // Wall 40 s per 5000 steps: a run paused or crowded beside its CPU time.
      m << "eval," << e * 5000 << "," << e * 40 << "," << e << ",100,1000,0,0,0,1,1";
      m << (cpu.empty() ? "" : "," + cpu[e - 1]) << "\n";
    }
  };
  make("sac-s0", "sac", 0, {"500", "1000"});
  make("sac-s1", "sac", 1, {"1500", "3000"});
  make("bsac-s0", "hopper-3p", 0, {"500", "1000"});
  make("bsac-s1", "hopper-3p", 1, {});  // begun by an engine before the column
  ReportOptions o;
  o.dirs = {dir.string()};
  o.budgets = {10000};
  std::stringstream s;
  s << std::ifstream(WriteReport(o)).rdbuf();
  const std::string md = s.str();
  // SAC: CPU 1000 and 3000 s, mean 2000 s = 0.56 h, 10000 / 2000 = 5 env steps per CPU second;
  // wall 80 s = 0.02 h either way.
  EXPECT_NE(md.find("| 0.02 | 0.56 | 5 |"), std::string::npos) << md;
  // BSAC: one seed has no CPU time, so 10000 / 80 = 125 per wall second.
  EXPECT_NE(md.find("| 0.02 | - | 125 wall |"), std::string::npos) << md;
  EXPECT_NE(md.find("| sac-s1 | Hopper-v2 | 10000 | 10000 | 0.02 | 0.83 |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| bsac-s1 | Hopper-v2 | 10000 | 10000 | 0.02 | - |"), std::string::npos)
      << md;
  // Runs with evaluations but no finished training episode: the training picture is left out.
  EXPECT_TRUE(fs::exists(dir / "report" / "Hopper-v2-eval.png"));
  EXPECT_FALSE(fs::exists(dir / "report" / "Hopper-v2-train.png"));
  EXPECT_NE(md.find("No training episodes recorded yet: no training picture."), std::string::npos)
      << md;
}

// A report of synthetic runs with known returns: two groups, one of them with a seed that did
// not reach the last budget.
TEST(Report, SyntheticRunsGiveTheirKnownMeans) {
  const fs::path dir = fs::path(::testing::TempDir()) / "report_synthetic";
  fs::remove_all(dir);
  const auto make = [&](const std::string& name, const std::string& bsn, uint64_t seed,
                        double level, int evals) {
    std::ofstream m = TaskRun(dir, name, bsn, seed, 20000);
    m << "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max\n";
    for (int e = 1; e <= evals; ++e) {
      m << "train," << e * 5000 - 10 << "," << e * 10 << "," << e << "," << level / 2 << ",100,0,0,0\n";
      m << "eval," << e * 5000 << "," << e * 10 << "," << e << "," << level << ",1000,0,0,0\n";
    }
  };
  make("sac-s0", "sac", 0, 1000, 4);
  make("sac-s1", "sac", 1, 2000, 4);
  make("bsac-s0", "hopper-3p", 0, 500, 4);
  make("bsac-s1", "hopper-3p", 1, 700, 2);  // stopped at 10k
  // Where the runs ran (sessions.toml): a kernel change shows with its step, a repeat of the
  // same machine does not; a run without the file says so.
  const auto session = [](const char* kernels, const char* core, int step) {
    return fmt::format("[[session]]\nfrom_step = {}\ncpu = 'Zen'\nkernels = '{}'\nblas_core = '{}'\n"
                       "commit = 'abc1234'\n\n", step, kernels, core);
  };
  std::ofstream(dir / "sac-s0" / "sessions.toml")
      << session("avx512", "Haswell", 0) << session("avx512", "Haswell", 5000)
      << session("avx512", "Cooperlake", 12000);
  std::ofstream(dir / "sac-s1" / "sessions.toml") << "[[session]\n";
  ReportOptions o;
  o.dirs = {dir.string()};
  o.budgets = {10000, 20000};
  const std::string path = WriteReport(o);
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  const std::string md = s.str();
  // At 10k every seed is there: SAC's mean 1500, SE 500, IQM 1500; BSAC's 600.
  EXPECT_NE(md.find("| sac | 2 | 1500 | 500 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| bsac | 2 | 600 | 100 |"), std::string::npos) << md;
  // At 20k one BSAC seed is missing: shown as incomplete, not averaged.
  EXPECT_NE(md.find("| bsac | 2 | incomplete: 1 of 2 seeds reached 20k |"), std::string::npos) << md;
  EXPECT_TRUE(fs::exists(dir / "report" / "Hopper-v2-eval.png"));
  EXPECT_TRUE(fs::exists(dir / "report" / "Hopper-v2-train.png"));
  EXPECT_NE(md.find("| sac-s0 | Hopper-v2 | 20000 | 20000 | 0.01 | - | Zen, avx512 / Haswell, abc1234 "
                    "(from step 0); Zen, avx512 / Cooperlake, abc1234 (from step 12000) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| sac-s1 | Hopper-v2 | 20000 | 20000 | 0.01 | - | sessions.toml unreadable |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| bsac-s0 | Hopper-v2 | 20000 | 20000 | 0.01 | - | not recorded |"),
            std::string::npos)
      << md;

  // A comparison from grid.toml: at 10k BSAC's 500, 700 against SAC's 1000, 2000; at 20k BSAC
  // is short of seeds, which the row says. A group with no runs is named, not an error.
  std::ofstream(dir / "grid.toml") << R"([[comparison]]
a = "bsac"
b = "sac"
label = "BSAC against SAC"

[[comparison]]
a = "bsac"
b = "td3"
)";
  std::stringstream again;
  again << std::ifstream(WriteReport(o)).rdbuf();
  const std::string cmp = again.str();
  // diff 600 - 1500 = -900; P(a > b) = 0; 2 of C(4, 2) = 6 relabelings reach |900|: p = 0.33;
  // AUC: constant curves, so the same -900.
  EXPECT_NE(cmp.find("| BSAC against SAC | 600 (2) against 1500 (2) | -900 |"), std::string::npos)
      << cmp;
  EXPECT_NE(cmp.find("| 0.00 | 0.33 (6 splits) | -900 |"), std::string::npos) << cmp;
  EXPECT_NE(cmp.find("| BSAC against SAC | bsac has seeds short of 20k | | | | | |"),
            std::string::npos)
      << cmp;
  EXPECT_NE(cmp.find("| bsac against td3 | no runs of td3 yet |"), std::string::npos) << cmp;

  // --partial: a look at the grid while it runs. At 20k BSAC is the one seed that got there
  // (500), and the comparison sets it against SAC's two: of the 3 relabelings of {500} against
  // {1000, 2000} (differences -1000, -250, +1250) two reach |1000|: p = 2/3. At training
  // episode 3 (returns level / 2), bsac-s1 has 2 episodes: BSAC is its seed 0's 250, reached at
  // step 14990; without --partial that row is incomplete.
  o.episodes = {3};
  std::stringstream whole;
  whole << std::ifstream(WriteReport(o)).rdbuf();
  EXPECT_NE(whole.str().find("| bsac | 2 | incomplete: 1 of 2 seeds reached episode 3 |"),
            std::string::npos)
      << whole.str();
  o.partial = true;
  std::stringstream part;
  part << std::ifstream(WriteReport(o)).rdbuf();
  const std::string pm = part.str();
  EXPECT_NE(pm.find("--episodes 3 --partial`"), std::string::npos) << pm;
  EXPECT_NE(pm.find("| sac | 2 | 1500 | 500 |"), std::string::npos) << pm;
  EXPECT_NE(pm.find("| bsac | 1 of 2 | 500 | - | - | 500 |"), std::string::npos) << pm;
  EXPECT_NE(pm.find("| BSAC against SAC | 500 (1) against 1500 (2) | -1000 | - | 0.00 | "
                    "0.67 (3 splits) |"),
            std::string::npos)
      << pm;
  EXPECT_NE(pm.find("| bsac | 1 of 2 | 250 | - | - | 250 | 14990 |"), std::string::npos) << pm;
  EXPECT_EQ(pm.find("incomplete"), std::string::npos) << pm;
  o.partial = false;
  o.episodes.clear();

  // --grid takes the tables from another file (a source grid), over DIR/grid.toml.
  const fs::path other = fs::path(::testing::TempDir()) / "report_synthetic_grid.toml";
  std::ofstream(other) << "[[comparison]]\na = \"sac\"\nb = \"bsac\"\nlabel = \"from --grid\"\n"
                          "[[comparison]]\na = \"sax\"\nb = \"bsax\"\nlabel = \"a | typo\"\n";
  o.grids = {other.string()};
  std::stringstream third;
  third << std::ifstream(WriteReport(o)).rdbuf();
  EXPECT_NE(third.str().find("| from --grid | 1500 (2) against 600 (2) | +900 |"), std::string::npos)
      << third.str();
  EXPECT_EQ(third.str().find("BSAC against SAC"), std::string::npos);
  EXPECT_NE(third.str().find("## Comparisons that match no group here\n\n- a | typo: no runs of "
                             "sax or of bsax"),
            std::string::npos)
      << third.str();
  o.grids = {(dir / "missing.toml").string()};
  EXPECT_THROW(WriteReport(o), std::runtime_error);
}

// Several folders (two sweeps') are one report: a group of one compared with a group of the
// other, a comparison given by two grid files counted once, and the same run (settings and
// seed) in two folders refused rather than counted as two seeds.
TEST(Report, FoldersOfSeveralSweepsAreReportedTogether) {
  const fs::path root = fs::path(::testing::TempDir()) / "report_folders";
  fs::remove_all(root);
  const auto make = [&](const fs::path& dir, const std::string& name, const std::string& bsn,
                        uint64_t seed, double level) {
    std::ofstream m = TaskRun(dir, name, bsn, seed, 10000);
    m << "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max\n";
    for (int e = 1; e <= 2; ++e) m << "eval," << e * 5000 << ",10," << e << "," << level << ",1000,0,0,0\n";
  };
  make(root / "a", "sac_seed=0", "sac", 0, 1000);
  make(root / "a", "sac_seed=1", "sac", 1, 1400);
  make(root / "b", "bsac_seed=0", "hopper-3p", 0, 300);
  make(root / "b", "bsac_seed=1", "hopper-3p", 1, 500);
  const std::string table = "[[comparison]]\na = \"bsac\"\nb = \"sac\"\nlabel = \"across\"\n";
  std::ofstream(root / "g1.toml") << table;
  std::ofstream(root / "g2.toml") << table
                                   << "[[reference]]\nenv = \"Hopper-v2\"\nsteps = 10000\n"
                                      "label = \"R\"\nreturn = 900\n";
  ReportOptions o;
  o.dirs = {(root / "a").string(), (root / "b").string()};
  o.grids = {(root / "g1.toml").string(), (root / "g2.toml").string()};
  o.out = (root / "report").string();
  o.budgets = {10000};
  std::stringstream s;
  s << std::ifstream(WriteReport(o)).rdbuf();
  const std::string md = s.str();
  EXPECT_NE(md.find("4 runs in 2 groups"), std::string::npos) << md;
  EXPECT_NE(md.find("Made by `bsac report " + (root / "a").string() + " " + (root / "b").string() +
                    " --out " + o.out + " --grid " + (root / "g1.toml").string() + " --grid " +
                    (root / "g2.toml").string() + " --budgets 10000`"),
            std::string::npos)
      << md;
  // bsac 400 against sac 1200: -800, once.
  const std::string row = "| across | 400 (2) against 1200 (2) | -800 |";
  ASSERT_NE(md.find(row), std::string::npos) << md;
  EXPECT_EQ(md.find(row, md.find(row) + 1), std::string::npos) << md;
  EXPECT_NE(md.find("published (R; eval) |"), std::string::npos) << md;

  // Without --grid, each folder's grid.toml: here only b's.
  std::ofstream(root / "b" / "grid.toml") << table;
  o.grids.clear();
  std::stringstream again;
  again << std::ifstream(WriteReport(o)).rdbuf();
  EXPECT_NE(again.str().find(row), std::string::npos) << again.str();

  // A run of the same name and seed but other settings is a third group, told apart from the
  // first by its folder; a copy of a run under another name is refused.
  make(root / "b", "sac_seed=0", "independent-3", 0, 700);
  std::stringstream third;
  third << std::ifstream(WriteReport(o)).rdbuf();
  EXPECT_NE(third.str().find("5 runs in 3 groups"), std::string::npos) << third.str();
  const std::string sac_a = "sac (" + (root / "a").string() + ")";
  const std::string sac_b = "sac (" + (root / "b").string() + ")";
  EXPECT_NE(third.str().find("| " + sac_a + " | 2 | 1200 |"), std::string::npos) << third.str();
  EXPECT_NE(third.str().find("| " + sac_b + " | 1 | 700 |"), std::string::npos) << third.str();
  EXPECT_NE(third.str().find("| across | sac names 2 groups here: " + sac_a + ", " + sac_b +
                             "; name one |"),
            std::string::npos)
      << third.str();
  // Named so, a comparison takes one of them.
  std::ofstream(root / "g3.toml") << "[[comparison]]\na = \"bsac\"\nb = \"" << sac_b
                                  << "\"\nlabel = \"against b\"\n";
  o.grids = {(root / "g3.toml").string()};
  std::stringstream fourth;
  fourth << std::ifstream(WriteReport(o)).rdbuf();
  EXPECT_NE(fourth.str().find("| against b | 400 (2) against 700 (1) | -300 |"), std::string::npos)
      << fourth.str();
  o.grids.clear();
  make(root / "b", "copy", "sac", 1, 1400);
  try {
    WriteReport(o);
    ADD_FAILURE() << "a copy of a run was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((root / "a" / "sac_seed=1").string() + " and " +
                                         (root / "b" / "copy").string() + " are the same run"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(root / "b" / "copy");
  ReportOptions twice = o;
  twice.dirs = {(root / "a").string(), (root / "b" / ".." / "a").string()};
  try {
    WriteReport(twice);
    ADD_FAILURE() << "a folder given twice was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is given twice"), std::string::npos) << e.what();
  }
  // A sweep not started yet (an empty folder) is named, and the others are reported; with no
  // runs at all the report is refused.
  fs::create_directories(root / "c");
  ReportOptions later = o;
  later.dirs.push_back((root / "c").string());
  std::stringstream fifth;
  fifth << std::ifstream(WriteReport(later)).rdbuf();
  EXPECT_NE(fifth.str().find("5 runs in 3 groups"), std::string::npos) << fifth.str();
  EXPECT_NE(fifth.str().find((root / "c").string() + " holds no run folders yet."),
            std::string::npos)
      << fifth.str();
  later.dirs = {(root / "c").string()};
  try {
    WriteReport(later);
    ADD_FAILURE() << "a report of no runs was written";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((root / "c").string() + " holds no run folders"),
              std::string::npos)
        << e.what();
  }
  o.dirs.push_back((root / "g1.toml").string());  // not a folder of runs
  EXPECT_THROW(WriteReport(o), std::exception);
}

// Two tasks whose groups share names (each task's `sac`): a comparison goes to the task that
// holds both of its groups, and one across tasks is named in each task it touches.
TEST(Report, ComparisonsBelongToTheTaskHoldingBothGroups) {
  const fs::path dir = fs::path(::testing::TempDir()) / "report_two_tasks";
  fs::remove_all(dir);
  // Two sweeps' folders, one per task, each with its `sac`.
  const auto make = [&](const std::string& env, const std::string& folder, const std::string& name,
                        const std::string& bsn, uint64_t seed, double level) {
    std::ofstream m = TaskRun(dir / folder, name + "_seed=" + std::to_string(seed), bsn, seed, 10000, env);
    m << "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max\n";
    for (int e = 1; e <= 2; ++e) m << "eval," << e * 5000 << ",10," << e << "," << level << ",1000,0,0,0\n";
  };
  for (uint64_t seed = 0; seed < 2; ++seed) {
    make("Hopper-v2", "h", "sac", "sac", seed, 1000 + 100 * seed);
    make("Hopper-v2", "h", "bsac3", "hopper-3p", seed, 800 + 100 * seed);
    make("Walker2d-v2", "w", "sac", "sac", seed, 2000 + 100 * seed);
    make("Walker2d-v2", "w", "bsac5", "walker2d-5p", seed, 2500 + 100 * seed);
  }
  std::ofstream(dir / "grid.toml") << R"([[comparison]]
a = "bsac3"
b = "sac"
label = "BSAC-3P against SAC"

[[comparison]]
a = "bsac5"
b = "sac"
label = "BSAC-5P against SAC"

[[comparison]]
a = "bsac3"
b = "bsac5"
label = "across tasks"
)";
  ReportOptions o;
  o.dirs = {(dir / "h").string(), (dir / "w").string()};
  o.grids = {(dir / "grid.toml").string()};
  o.out = (dir / "report").string();
  o.budgets = {10000};
  std::stringstream s;
  s << std::ifstream(WriteReport(o)).rdbuf();
  const std::string md = s.str();
  const size_t walker = md.find("## Walker2d-v2");
  ASSERT_NE(walker, std::string::npos) << md;
  const std::string hopper = md.substr(0, walker), walk = md.substr(walker);
  // Hopper: BSAC 850 against SAC 1050; Walker2d: 2550 against 2050.
  EXPECT_NE(hopper.find("| BSAC-3P against SAC | 850 (2) against 1050 (2) | -200 |"),
            std::string::npos)
      << md;
  EXPECT_EQ(hopper.find("BSAC-5P against SAC"), std::string::npos) << md;
  EXPECT_NE(walk.find("| BSAC-5P against SAC | 2550 (2) against 2050 (2) | +500 |"),
            std::string::npos)
      << md;
  EXPECT_EQ(walk.find("BSAC-3P against SAC"), std::string::npos) << md;
  EXPECT_NE(hopper.find("| across tasks | bsac5 is a Walker2d-v2 group |"), std::string::npos) << md;
  EXPECT_NE(walk.find("| across tasks | bsac3 is a Hopper-v2 group |"), std::string::npos) << md;
}

// Published figures are compared with ours of their kind (eval: the score; train: the training
// average; max-eval: the best mean evaluation), seeds differing in bookkeeping settings stay
// one group, and the report names the command that made it. Returns ramp with the evaluation
// index e: eval level * e, train level * e / 2.
TEST(Report, PublishedFiguresAreComparedWithOursOfTheSameKind) {
  const fs::path dir = fs::path(::testing::TempDir()) / "report_references";
  fs::remove_all(dir);
  for (const auto& [seed, level] : {std::pair<uint64_t, double>{0, 100}, {1, 300}}) {
    const fs::path run = dir / ("sac_seed=" + std::to_string(seed));
    fs::create_directories(run);
    RunConfig c;
    c.env = "Hopper-v2";
    c.seed = seed;
    c.steps = 20000;
    c.out = run.string();
    c.Set("bsn", std::string("sac"));
    if (seed == 1) {  // how the run reports, not what it learns
      c.verbosity = 0;
      c.keep_checkpoints = 7;
      c.log_every_seconds = 3;
    }
    std::ofstream(run / "config.toml") << ToToml(c);
    std::ofstream m(run / "metrics.csv");
    m << "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max\n";
    for (int e = 1; e <= 4; ++e) {
      m << "train," << e * 5000 - 10 << "," << e << "," << e << "," << level * e / 2 << ",100,0,0,0\n";
      m << "eval," << e * 5000 << "," << e << "," << e << "," << level * e << ",1000,0,0,0\n";
    }
  }
  std::ofstream(dir / "grid.toml") << R"([[reference]]
env = "Hopper-v2"
label = "A"
metric = "eval"
steps = 10000
return = 200

[[reference]]
env = "Hopper-v2"
label = "B"
metric = "train"
steps = 15000
return = 150

[[reference]]
env = "Hopper-v2"
label = "C"
metric = "max-eval"
steps = 20000
return = 1000

[[reference]]
env = "Hopper-v2"
label = "D | E"
steps = 20000
return = 400

[[reference]]
env = "Hopper-v2"
label = "F at 1M"
steps = 1000000
return = 3300

[[reference]]
env = "Walker2d-v2"
label = "another task's"
steps = 1000000
return = 4500
)";
  ReportOptions o;
  o.dirs = {dir.string()};
  o.budgets = {10000, 15000, 20000};
  std::ifstream in(WriteReport(o));
  std::stringstream s;
  s << in.rdbuf();
  const std::string md = s.str();
  EXPECT_NE(md.find("Made by `bsac report " + dir.string() + " --budgets 10000 15000 20000`"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("1 groups"), std::string::npos) << md;
  // 10k: scores 1.5 level = 150, 450 -> 300.
  EXPECT_NE(md.find("published (A; eval) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 200 | +100 (300) |"), std::string::npos) << md;
  // 15k: training averages level = 100, 300 -> 200.
  EXPECT_NE(md.find("| 150 | +50 (200) |"), std::string::npos) << md;
  // 20k: the mean curve peaks at e = 4: (400 + 1200) / 2 = 800; beside it, a second figure at
  // the same budget gets columns of its own: the score, the mean of evaluations 1-4 (250 and
  // 750), 500.
  EXPECT_NE(md.find("published (C; max-eval) | ours - published | published (D \\| E; eval) | "
                    "ours - published |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| 1000 | -200 (800) | 400 | +100 (500) |\n"), std::string::npos) << md;
  // A figure at a budget the runs have not reached is listed, once, in its task's section only.
  const std::string beyond = "### Published figures at budgets not tabulated here\n\n"
                             "| published | metric | env steps | return |\n|---|---|---|---|\n"
                             "| F at 1M | eval | 1M | 3300 |\n";
  EXPECT_NE(md.find(beyond), std::string::npos) << md;
  EXPECT_EQ(md.find("another task's"), std::string::npos) << md;
}

// On the paper's axis: at training episode E each seed's figure is the mean return of its
// episodes E-99 to E, with the env steps they took; published figures given at an episode join
// that table, and the grid's comparisons are made of the same per-seed figures. Episode i of a
// run returns level + i at step i * 10 (seed 0) or i * 20 (seed 1).
TEST(Report, TrainingEpisodeTablesOnThePapersAxis) {
  const fs::path dir = fs::path(::testing::TempDir()) / "report_episodes";
  fs::remove_all(dir);
  for (const auto& [group, alpha, level0] : {std::tuple<std::string, double, double>{"x", 1.0, 0.5},
                                             {"y", 0.2, 1000.5}}) {
    for (uint64_t seed : {0, 1}) {
      const fs::path run = dir / (group + "_seed=" + std::to_string(seed));
      fs::create_directories(run);
      RunConfig c;
      c.env = "Hopper-v2";
      c.seed = seed;
      c.out = run.string();
      c.Set("bsn", std::string("sac"));
      c.Set("initial_alpha", alpha);
      std::ofstream(run / "config.toml") << ToToml(c);
      std::ofstream m(run / "metrics.csv");
      m << "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max\n";
      for (int i = 1; i <= 150; ++i) {
        m << "train," << i * 10 * (seed + 1) << ",0," << i << "," << level0 + 100 * seed + i
          << ",10,0,0,0\n";
      }
    }
  }
  std::ofstream(dir / "grid.toml") << R"([[reference]]
env = "Hopper-v2"
episodes = 120
label = "P"
return = 500

[[reference]]
env = "Hopper-v2"
episodes = 200
label = "beyond every run"
return = 1

[[comparison]]
a = "y"
b = "x"
)";
  ReportOptions o;
  o.dirs = {dir.string()};
  o.episodes = {50};
  std::ifstream in(WriteReport(o));
  std::stringstream s;
  s << in.rdbuf();
  const std::string md = s.str();
  EXPECT_NE(md.find("Made by `bsac report " + dir.string() + " --episodes 50`"), std::string::npos)
      << md;
  // Episode 50: the mean of returns 1..50 is level + 25.5: x 26 and 126, y 1026 and 1126.
  EXPECT_NE(md.find("| group | seeds | train avg (episodes 1-50) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| x | 2 | 76 | 50 | [-559, 711] | 76 | 750 |"), std::string::npos) << md;
  // Episode 120: returns 21..120, level + 70.5; steps 1200 and 2400.
  EXPECT_NE(md.find("| group | seeds | train avg (episodes 21-120) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| x | 2 | 121 | 50 | [-514, 756] | 121 | 1800 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| y | 2 | 1121 | 50 | [486, 1756] | 1121 | 1800 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| published: P | | 500 | | | | |"), std::string::npos) << md;
  // Welch: SE of the difference sqrt(5000 / 2 * 2) = 70.7 on 2 df, t 4.303: +-304. No AUC on the
  // episode axis: the row ends with the permutation p of the 6 relabellings.
  EXPECT_NE(md.find("| y against x | 1121 (2) against 121 (2) | +1000 | [+696, +1304] | 1.00 | "
                    "0.33 (6 splits) |\n"),
            std::string::npos)
      << md;
  EXPECT_EQ(md.find("Training episode 200"), std::string::npos) << md;  // no run got there
  EXPECT_NE(md.find("No group has every seed at training episode 200 yet."), std::string::npos);
  EXPECT_EQ(md.find("beyond every run"), std::string::npos) << md;
}

// `bsac plot` averages only seeds: runs of other settings under one label are two series,
// named apart by their folders; a seed differing only in bookkeeping joins its group.
TEST(GroupRuns, SeedsFormASeriesOtherSettingsAnother) {
  const fs::path dir = fs::path(::testing::TempDir()) / "plot_groups";
  fs::remove_all(dir);
  const auto make = [&](const std::string& name, uint64_t seed, double alpha, int verbosity) {
    const fs::path run = dir / name;
    fs::create_directories(run);
    RunConfig c;
    c.env = "Walker2d-v2";
    c.seed = seed;
    c.out = run.string();
    c.verbosity = verbosity;
    c.Set("bsn", std::string("sac"));
    c.Set("initial_alpha", alpha);
    std::ofstream(run / "config.toml") << ToToml(c);
    return run.string();
  };
  const std::vector<std::string> runs = {make("paper_seed=0", 0, 1.0, 1),
                                         make("paper_seed=1", 1, 1.0, 0),
                                         make("paper-alpha0.2_seed=0", 0, 0.2, 1)};
  const std::vector<PlotSeries> series = GroupRuns(runs);
  ASSERT_EQ(series.size(), 2u);
  EXPECT_EQ(series[0].runs, (std::vector<std::string>{runs[0], runs[1]}));
  EXPECT_EQ(series[1].runs, (std::vector<std::string>{runs[2]}));
  EXPECT_NE(series[0].label, series[1].label);
  EXPECT_NE(series[0].label.find("(paper)"), std::string::npos) << series[0].label;
  EXPECT_NE(series[1].label.find("(paper-alpha0.2)"), std::string::npos) << series[1].label;
}

}  // namespace
}  // namespace bsac::engine
