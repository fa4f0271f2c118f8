#include "engine/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "engine/config.h"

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
  // A constant has a zero-width interval; one seed has no standard error.
  const SeedStats c = Summarize({7, 7, 7});
  EXPECT_DOUBLE_EQ(c.ci_lo, 7.0);
  EXPECT_DOUBLE_EQ(c.ci_hi, 7.0);
  EXPECT_DOUBLE_EQ(Summarize({5}).se, 0.0);
}

// The bootstrap interval of the mean of many normal values is close to mean +- 1.96 SE (the
// normal approximation, computed here independently).
TEST(Summarize, BootstrapIntervalMatchesTheNormalApproximation) {
  std::mt19937 gen(1);
  std::normal_distribution<double> n(100.0, 20.0);
  std::vector<double> v(400);
  for (auto& x : v) x = n(gen);
  const SeedStats s = Summarize(v);
  const double half = 1.959964 * s.se;
  EXPECT_NEAR(s.ci_lo, s.mean - half, 0.1 * half);
  EXPECT_NEAR(s.ci_hi, s.mean + half, 0.1 * half);
  // Reproducible: the same seed gives the same interval.
  EXPECT_EQ(Summarize(v).ci_lo, s.ci_lo);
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

// A report of synthetic runs with known returns: two groups, one of them with a seed that did
// not reach the last budget.
TEST(Report, SyntheticRunsGiveTheirKnownMeans) {
  const fs::path dir = fs::path(::testing::TempDir()) / "report_synthetic";
  fs::remove_all(dir);
  const auto make = [&](const std::string& name, const std::string& bsn, uint64_t seed,
                        double level, int evals) {
    const fs::path run = dir / name;
    fs::create_directories(run);
    RunConfig c;
    c.env = "Hopper-v2";
    c.seed = seed;
    c.steps = 20000;
    c.out = run.string();
    c.Set("bsn", bsn);
    std::ofstream(run / "config.toml") << ToToml(c);
    std::ofstream m(run / "metrics.csv");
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
  ReportOptions o;
  o.dir = dir.string();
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
}

}  // namespace
}  // namespace bsac::engine
