// `bsac sweep` with the real binary: a small grid run two at a time, stopped by SIGTERM,
// continued and finished equals the same runs made alone; shards cover the grid once; a bad
// grid reports every error before anything starts.
#include "engine/sweep.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <thread>

#include "engine/checkpoint_keeper.h"
#include "engine/config.h"
#include "engine/metrics.h"
#include "io/h5_file.h"
#include "tests/support/files.h"
#include "tests/support/process.h"

extern char** environ;

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;
using bsac::testing::BsacBinary;
using bsac::testing::RunProcess;
using bsac::testing::FloatDatasets;
using bsac::testing::FreshDir;

fs::path WriteGrid(const std::string& name, const std::string& text) {
  const fs::path path = fs::path(::testing::TempDir()) / name;
  std::ofstream(path) << text;
  return path;
}

constexpr const char* kGrid = R"(steps = 3000
eval_every = 1000
eval_episodes = 1
random_steps = 300
hidden = 32
batch = 64
bsn = "sac"

[axes]
env = ["Hopper-v2", "Walker2d-v2"]
seed = [0, 1]
)";

// `bsac sweep GRID --out OUT --jobs 2` in the background: its pid, 0 if it did not start.
pid_t StartSweep(const fs::path& grid, const fs::path& out) {
  std::vector<std::string> args = {BsacBinary(), "sweep", grid.string(), "--out", out.string(),
                                   "--jobs", "2"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  return posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) == 0 ? pid : 0;
}

// Polls `done` every `poll` until it holds or `limit` has passed.
template <class Done>
void WaitUntil(const Done& done, std::chrono::milliseconds poll, std::chrono::seconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(poll);
}

// SIGTERM to the sweep, then its wait status.
int StopSweep(pid_t pid) {
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

TEST(Sweep, InterruptedAndContinuedEqualsEachRunAlone) {
  const fs::path grid = WriteGrid("sweep_grid.toml", kGrid);
  const fs::path out = FreshDir("sweep_out");
  // Start, then SIGTERM once the first checkpoints exist.
  const pid_t pid = StartSweep(grid, out);
  ASSERT_NE(pid, 0);
  WaitUntil(
      [&] {
        return !CheckpointKeeper::List((out / "env=Hopper-v2_seed=0" / "checkpoints").string())
                    .empty();
      },
      std::chrono::milliseconds(20), std::chrono::seconds(120));
  const int status = StopSweep(pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const auto listed = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string(),
                                  "--list"});
  EXPECT_NE(listed.out.find("4 runs"), std::string::npos) << listed.out;
  EXPECT_NE(listed.out.find("pending"), std::string::npos) << listed.out;  // seed 1 not begun

  // The same command finishes it.
  const auto again = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string(),
                                 "--jobs", "2"});
  ASSERT_EQ(again.exit_code, 0) << again.out << again.err;
  EXPECT_NE(again.out.find("resuming env=Hopper-v2_seed=0"), std::string::npos)
      << again.out;
  EXPECT_NE(again.out.find("4 of 4 runs done"), std::string::npos) << again.out;
  EXPECT_TRUE(fs::exists(out / "grid.toml"));
  // The report over the finished grid: one group per task, two seeds each.
  const auto report = RunProcess({BsacBinary(), "report", out.string(), "--budgets", "3000"});
  ASSERT_EQ(report.exit_code, 0) << report.err;
  std::ifstream md(out / "report" / "report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("## Hopper-v2"), std::string::npos) << text;
  EXPECT_NE(text.find("| env=Hopper-v2 | 2 | "), std::string::npos) << text;
  EXPECT_NE(text.find("| env=Walker2d-v2 | 2 | "), std::string::npos) << text;

  // Each run alone, from the config the sweep wrote for it.
  for (const char* name : {"env=Hopper-v2_seed=0", "env=Walker2d-v2_seed=1"}) {
    const fs::path alone = FreshDir(std::string("sweep_alone_") + name);
    const auto r = RunProcess({BsacBinary(), "train", "--config",
                               (out / ".sweep" / (std::string(name) + ".toml")).string(), "--out",
                               alone.string(), "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto a = FloatDatasets((alone / "checkpoints" / "checkpoint-3000.h5").string());
    const auto b = FloatDatasets((out / name / "checkpoints" / "checkpoint-3000.h5").string());
    ASSERT_FALSE(a.empty());
    EXPECT_EQ(a, b) << name;
  }
}

// A grid whose steps grow past its finished runs extends them (`bsac resume --steps`): each then
// equals the run trained to the new budget from the start. An algorithm tied to its budget
// (PPO's annealed learning rate) is named as one that cannot grow.
TEST(Sweep, ARaisedBudgetExtendsFinishedRuns) {
  const std::string settings = "eval_every = 500\neval_episodes = 1\nrandom_steps = 300\n"
                               "hidden = 32\nbatch = 64\nbsn = \"sac\"\nenv = \"Hopper-v2\"\n"
                               "[axes]\nseed = [0]\n";
  const fs::path shorter = WriteGrid("sweep_extend_1000.toml", "steps = 1000\n" + settings);
  const fs::path longer = WriteGrid("sweep_extend_2000.toml", "steps = 2000\n" + settings);
  const fs::path out = FreshDir("sweep_extend"), fresh = FreshDir("sweep_extend_fresh");
  const auto first = RunProcess({BsacBinary(), "sweep", shorter.string(), "--out", out.string()});
  ASSERT_EQ(first.exit_code, 0) << first.out << first.err;
  const auto listed =
      RunProcess({BsacBinary(), "sweep", longer.string(), "--out", out.string(), "--list"});
  EXPECT_NE(listed.out.find("done at step 1000; the grid extends it to 2000"), std::string::npos)
      << listed.out;
  const auto grown = RunProcess({BsacBinary(), "sweep", longer.string(), "--out", out.string()});
  ASSERT_EQ(grown.exit_code, 0) << grown.out << grown.err;
  EXPECT_NE(grown.out.find("1 of 1 runs done"), std::string::npos) << grown.out;
  ASSERT_EQ(RunProcess({BsacBinary(), "sweep", longer.string(), "--out", fresh.string()}).exit_code,
            0);
  const auto a = FloatDatasets((out / "seed=0" / "checkpoints" / "checkpoint-2000.h5").string());
  const auto b = FloatDatasets((fresh / "seed=0" / "checkpoints" / "checkpoint-2000.h5").string());
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  // Every evaluation and episode as the fresh run's, each once.
  const auto rows = [](const fs::path& run) {
    std::vector<std::pair<std::string, double>> out;
    for (const MetricRow& r : ReadMetricRows((run / "metrics.csv").string())) {
      out.emplace_back(r.kind, r.value);
    }
    return out;
  };
  EXPECT_EQ(rows(out / "seed=0"), rows(fresh / "seed=0"));

  const fs::path ppo = WriteGrid("sweep_extend_ppo.toml",
                                 "algo = \"ppo\"\nsteps = 4096\n[axes]\nseed = [0]\n");
  const fs::path ppo_out = FreshDir("sweep_extend_ppo");
  fs::create_directories(ppo_out / "seed=0");
  RunConfig made("ppo");
  made.steps = 2048;
  std::ofstream(ppo_out / "seed=0" / "config.toml") << ToToml(made);
  const auto refused =
      RunProcess({BsacBinary(), "sweep", ppo.string(), "--out", ppo_out.string(), "--list"});
  EXPECT_NE(refused.out.find("steps is 2048, the grid says 4096, and ppo cannot be extended: with "
                             "anneal_lr"),
            std::string::npos)
      << refused.out;
}

// Runs finished in a folder of records (config.toml and metrics.csv, as experiments/record.sh
// keeps them) are not run again by a sweep into a new folder; a record that is unfinished or of
// other settings is said and its run made.
TEST(Sweep, RecordedRunsAreNotRunAgain) {
  const std::string settings = "steps = 1000\neval_every = 500\neval_episodes = 1\n"
                               "random_steps = 300\nbatch = 64\nbsn = \"sac\"\n"
                               "env = \"Hopper-v2\"\n[axes]\nseed = [0, 1, 2]\n";
  const fs::path grid = WriteGrid("sweep_recorded.toml", "hidden = 32\n" + settings);
  const fs::path first = FreshDir("sweep_recorded_first"), records = FreshDir("sweep_records");
  ASSERT_EQ(RunProcess({BsacBinary(), "sweep", grid.string(), "--out", first.string()}).exit_code,
            0);
  const auto record = [&](const std::string& run) {
    fs::create_directories(records / run);
    for (const char* file : {"config.toml", "metrics.csv"}) {
      fs::copy_file(first / run / file, records / run / file);
    }
  };
  record("seed=0");
  record("seed=1");
  record("seed=2");
  // seed=1's record lost its final evaluation (the last line); seed=2's is of a wider network.
  {
    std::ifstream in(records / "seed=1" / "metrics.csv");
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    ASSERT_EQ(lines.back().rfind("eval,1000,", 0), 0u) << lines.back();
    lines.pop_back();
    std::ofstream cut(records / "seed=1" / "metrics.csv", std::ios::trunc);
    for (const auto& line : lines) cut << line << "\n";
  }
  {
    std::string config = bsac::testing::ReadText((records / "seed=2" / "config.toml").string());
    const size_t at = config.find("hidden = 32");
    ASSERT_NE(at, std::string::npos) << config;
    config.replace(at, 11, "hidden = 48");
    std::ofstream(records / "seed=2" / "config.toml", std::ios::trunc) << config;
  }

  const fs::path second = FreshDir("sweep_recorded_second");
  const auto listed = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", second.string(),
                                  "--recorded", records.string(), "--list"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_NE(listed.out.find("seed=0" + std::string(54, ' ') + " recorded in " + records.string()),
            std::string::npos)
      << listed.out;
  EXPECT_NE(listed.out.find("pending (its record in " + records.string() +
                            " ends at evaluation step 500 of 1000)"),
            std::string::npos)
      << listed.out;
  EXPECT_NE(listed.out.find("holds other settings: hidden is 48, the grid says 32"),
            std::string::npos)
      << listed.out;
  // The recorded run is not one to go; the other two have no finished run to be timed by.
  EXPECT_NE(listed.out.find("\n2 runs to go, none with an estimate yet"), std::string::npos)
      << listed.out;

  const auto ran = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", second.string(),
                               "--recorded", records.string()});
  ASSERT_EQ(ran.exit_code, 0) << ran.out << ran.err;
  EXPECT_NE(ran.out.find("0 done, 1 recorded, 2 to run"), std::string::npos) << ran.out;
  EXPECT_NE(ran.out.find("3 of 3 runs done (1 of them recorded)"), std::string::npos) << ran.out;
  EXPECT_FALSE(fs::exists(second / "seed=0"));
  // The runs made equal the first sweep's: the records changed nothing but what ran.
  for (const char* run : {"seed=1", "seed=2"}) {
    EXPECT_EQ(FloatDatasets((second / run / "checkpoints" / "checkpoint-1000.h5").string()),
              FloatDatasets((first / run / "checkpoints" / "checkpoint-1000.h5").string()))
        << run;
  }
  // A record folder that does not exist is refused before anything runs.
  const auto missing = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", second.string(),
                                   "--recorded", (records / "none").string(), "--list"});
  EXPECT_NE(missing.exit_code, 0);
}

// A stop that reaches runs still starting (before they handle signals: the default action ends
// them) leaves them to start again next time; none is marked failed.
TEST(Sweep, AStopAsRunsStartMarksNoneFailed) {
  const fs::path grid = WriteGrid("sweep_grid_start.toml", kGrid);
  const fs::path out = FreshDir("sweep_out_start");
  const pid_t pid = StartSweep(grid, out);
  ASSERT_NE(pid, 0);
  // The pid files are written as the runs are spawned: stop then, while they load.
  WaitUntil(
      [&] {
        return fs::exists(out / ".sweep" / "env=Hopper-v2_seed=0.pid") &&
               fs::exists(out / ".sweep" / "env=Walker2d-v2_seed=0.pid");
      },
      std::chrono::milliseconds(1), std::chrono::seconds(60));
  const int status = StopSweep(pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  for (const char* name : {"env=Hopper-v2_seed=0", "env=Walker2d-v2_seed=0"}) {
    EXPECT_FALSE(fs::exists(out / ".sweep" / (std::string(name) + ".failed"))) << name;
  }
  const auto listed = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string(),
                                  "--list"});
  EXPECT_EQ(listed.out.find("failed"), std::string::npos) << listed.out;
}

TEST(Sweep, ShardsCoverTheGridOnce) {
  const fs::path grid = WriteGrid("sweep_shards.toml", kGrid);
  const fs::path out = FreshDir("sweep_shards");
  std::multiset<std::string> seen;
  for (const char* shard : {"0/2", "1/2"}) {
    const auto r = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string(),
                               "--shard", shard, "--list"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::istringstream lines(r.out);
    std::string line;
    while (std::getline(lines, line)) {
      if (line.rfind("  env=", 0) == 0) seen.insert(line.substr(2, line.find(' ', 2) - 2));
    }
  }
  // Listing reads only: no grid.toml replaces the record of the grid that ran.
  EXPECT_FALSE(fs::exists(out / "grid.toml"));
  const Grid g = ReadGrid(grid.string(), out.string());
  ASSERT_EQ(g.runs.size(), 4u);
  ASSERT_EQ(seen.size(), 4u);
  for (const auto& r : g.runs) EXPECT_EQ(seen.count(r.name), 1u) << r.name;
  // Seed first: both tasks of seed 0 come before seed 1.
  EXPECT_EQ(g.runs[0].name, "env=Hopper-v2_seed=0");
  EXPECT_EQ(g.runs[1].name, "env=Walker2d-v2_seed=0");
  SweepOptions o;
  EXPECT_THROW(ParseShard("2/2", o), std::invalid_argument);
  EXPECT_THROW(ParseShard("1", o), std::invalid_argument);
  ParseShard("3/8", o);
  EXPECT_EQ(o.shard_index, 3);
  EXPECT_EQ(o.shard_count, 8);
}

// --runs takes the runs whose names match a shell pattern (with shards: within the shard); a
// pattern that matches no run of the grid is an error, not an empty sweep.
TEST(Sweep, RunsPatternsSelectByName) {
  const fs::path grid = WriteGrid("sweep_runs.toml", kGrid);
  const fs::path out = FreshDir("sweep_runs");
  const auto names = [](const std::string& text) {
    std::set<std::string> got;
    std::istringstream lines(text);
    std::string line;
    while (std::getline(lines, line)) {
      if (line.rfind("  env=", 0) == 0) got.insert(line.substr(2, line.find(' ', 2) - 2));
    }
    return got;
  };
  auto r = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string(), "--list",
                       "--runs", "*Walker*", "--runs", "env=Hopper-v2_seed=[1]"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(names(r.out), (std::set<std::string>{"env=Walker2d-v2_seed=0", "env=Walker2d-v2_seed=1",
                                                 "env=Hopper-v2_seed=1"}))
      << r.out;
  EXPECT_NE(r.out.find("4 runs, 3 selected by --runs"), std::string::npos) << r.out;
  // Shard 0/2 holds runs 0 and 2 (both Hopper); of them, --runs keeps seed 1.
  r = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string(), "--list",
                  "--shard", "0/2", "--runs", "*seed=1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(names(r.out), (std::set<std::string>{"env=Hopper-v2_seed=1"})) << r.out;
  EXPECT_NE(r.out.find("4 runs, 1 in shard 0/2 by --runs"), std::string::npos) << r.out;
  r = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string(), "--runs",
                  "env=Walker2d_seed=0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--runs 'env=Walker2d_seed=0' matches no run of"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "env=Hopper-v2_seed=0")) << "a bad pattern started runs";
  EXPECT_FALSE(fs::exists(out / "grid.toml")) << "a bad pattern wrote the folder's grid";
}

// --list estimates the time still needed: a pending run from the finished runs of its group
// (here one whose metrics say 7200 s for its 3000 steps: 2.4 s per step, so 2.0 h for another
// 3000), a run of a group with none finished not at all; the closing line adds them up, and a
// sweep's first lines say it of the runs it is about to run.
TEST(Sweep, ListEstimatesTheTimeToGo) {
  const fs::path grid = WriteGrid("sweep_eta.toml", kGrid);
  const fs::path out = FreshDir("sweep_eta");
  const auto ran = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string(),
                               "--runs", "env=Hopper-v2_seed=0"});
  ASSERT_EQ(ran.exit_code, 0) << ran.out << ran.err;
  std::ofstream(out / "env=Hopper-v2_seed=0" / "metrics.csv")
      << "kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max\n"
         "eval,1000,2400,1,10,1000,0,0,0\n"
         "eval,3000,7200,3,30,1000,0,0,0\n";
  const auto listed = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string(),
                                  "--list", "--jobs", "2"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  const auto line_of = [&](const std::string& name) {
    const size_t at = listed.out.find("  " + name + " ");
    return at == std::string::npos ? std::string()
                                   : listed.out.substr(at, listed.out.find('\n', at) - at);
  };
  EXPECT_NE(line_of("env=Hopper-v2_seed=0").find("done"), std::string::npos) << listed.out;
  EXPECT_NE(line_of("env=Hopper-v2_seed=1")
                .find("pending (about 2.0 h, as its group's finished runs took)"),
            std::string::npos)
      << listed.out;
  EXPECT_EQ(line_of("env=Walker2d-v2_seed=1").find("about"), std::string::npos) << listed.out;
  EXPECT_NE(listed.out.find("about 2.0 h to go over 1 run, run after run (2 at once: about 1.0 "
                            "h); 2 more without an estimate"),
            std::string::npos)
      << listed.out;
  // A sweep says the same of its queue as it starts.
  const auto next = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string(),
                                "--runs", "env=Hopper-v2_seed=1", "--jobs", "1"});
  ASSERT_EQ(next.exit_code, 0) << next.out << next.err;
  EXPECT_NE(next.out.find("bsac sweep: about 2.0 h to go over 1 run, run after run\n"),
            std::string::npos)
      << next.out;
}

TEST(Sweep, VariantsMultiplyAndApplyWhereTheySay) {
  const fs::path grid = WriteGrid("sweep_variants.toml", std::string(kGrid) + R"(
[[variant]]
name = "paper"
variant = "v-network"
only = {env = ["Walker2d-v2"]}

[[variant]]
name = "modern"
)");
  const Grid g = ReadGrid(grid.string(), FreshDir("sweep_variants").string());
  ASSERT_EQ(g.runs.size(), 6u);  // 2 seeds x (1 paper + 2 modern)
  // Seed first, then the variants in file order.
  EXPECT_EQ(g.runs[0].name, "paper_env=Walker2d-v2_seed=0");
  EXPECT_EQ(g.runs[1].name, "modern_env=Hopper-v2_seed=0");
  int paper = 0;
  for (const auto& r : g.runs) {
    if (r.variant != "paper") continue;
    ++paper;
    EXPECT_EQ(r.config.env, "Walker2d-v2");
    EXPECT_EQ(std::get<double>(r.config.Get("reward_scale")), 2.0);  // implied by v-network
    EXPECT_EQ(r.config.threads, 1);
  }
  EXPECT_EQ(paper, 2);
}

// [[comparison]] names two groups of the grid; the resolved grid keeps it for the report, and a
// name that is no group is an error that lists the groups.
TEST(Sweep, ComparisonsNameGroupsOfTheGrid) {
  const std::string body = R"(steps = 1000
[axes]
seed = [0, 1]
bsn = ["sac", "hopper-3p"]
env = ["Hopper-v2"]
[[comparison]]
a = "bsn=hopper-3p_env=Hopper-v2"
b = "bsn=sac_env=Hopper-v2"
label = "BSAC against SAC"
)";
  const Grid g = ReadGrid(WriteGrid("sweep_compare.toml", body).string(),
                          FreshDir("sweep_compare").string());
  ASSERT_EQ(g.comparisons.size(), 1u);
  EXPECT_EQ(g.comparisons[0].a, "bsn=hopper-3p_env=Hopper-v2");
  EXPECT_NE(g.resolved_toml.find("[[comparison]]\na = \"bsn=hopper-3p_env=Hopper-v2\"\nb = "
                                 "\"bsn=sac_env=Hopper-v2\"\nlabel = \"BSAC against SAC\""),
            std::string::npos)
      << g.resolved_toml;
  std::string typo = body;
  typo.replace(typo.find("b = \"bsn=sac_"), 13, "b = \"bsn=sax_");
  try {
    ReadGrid(WriteGrid("sweep_compare_typo.toml", typo).string(), FreshDir("sweep_compare2").string());
    ADD_FAILURE() << "a comparison of an unknown group was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("names 'bsn=sax_env=Hopper-v2', which is no group of "
                                         "this grid (its groups: bsn=hopper-3p_env=Hopper-v2, "
                                         "bsn=sac_env=Hopper-v2)"),
              std::string::npos)
        << e.what();
  }
}

TEST(Sweep, EveryErrorOfABadGridIsReportedBeforeAnythingStarts) {
  const fs::path grid = WriteGrid("sweep_bad.toml", R"(steps = 1000
stepz = 5
[axes]
env = ["Hopper-v9", "Walker2d-v2"]
bsn = ["hopper-3p"]
[[reference]]
env = "Walker2d-v2"
steps = 1000
metric = "best"
return = 10
[[reference]]
env = "Walker2d-v2"
steps = 1000
episodes = 100
return = 10
[[reference]]
env = "Walker2d-v2"
episodes = 100
metric = "eval"
return = 10
[[comparison]]
a = "env=Walker2d-v2_bsn=hopper-3p"
)");
  const fs::path out = FreshDir("sweep_bad");
  const auto r = RunProcess({BsacBinary(), "sweep", grid.string(), "--out", out.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nothing was started"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unknown key 'stepz'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("Hopper-v9"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("hopper-3p"), std::string::npos) << r.err;  // 6 actions of Walker2d
  EXPECT_NE(r.err.find("metric 'best' is unknown (known: eval, train, max-eval)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("[[comparison]] 1 needs a = \"GROUP\" and b = \"GROUP\""), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("[[reference]] 2 needs env (string), return (number) and one of steps or "
                       "episodes"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("[[reference]] 3: at an episode count the metric is train"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace bsac::engine
