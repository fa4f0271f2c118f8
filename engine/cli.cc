#include "engine/cli.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "algo/bsn.h"
#include "algo/registry.h"
#include "engine/bench.h"
#include "engine/config.h"
#include "engine/plot.h"
#include "engine/report.h"
#include "engine/rollout.h"
#include "engine/sweep.h"
#include "engine/trainer.h"
#include "engine/version.h"
#include "kernels/isa.h"
#include "vecenv/registry.h"

namespace bsac::engine {
namespace {

std::string VersionText(const vecenv::MujocoVersion& mujoco) {
  return fmt::format("bsac {} ({} build, {}, commit {})\nMuJoCo {}\nkernels: {}\n", kEngineVersion,
                     kBuildType, kCompiler, GitCommit(), vecenv::FormatMujocoVersion(mujoco.library),
                     kernels::IsaDescription());
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read config file " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Train flags: one per setting of the engine's table and of every algorithm's (a key shared by
// algorithms is one flag), read as text and converted by the tables; the ones given override
// the configuration file, and one that does not apply to the chosen algorithm is refused.
struct TrainFlags {
  std::string config_file;
  bool quiet = false, verbose = false;
  struct Flag {
    std::string key;
    algo::SettingType type;
    CLI::Option* option = nullptr;
    std::string text;
  };
  std::vector<std::unique_ptr<Flag>> flags;

  void Add(CLI::App* app, const algo::SettingDesc& d, const algo::SettingValue& default_value,
           const std::string& group) {
    for (const auto& f : flags) {
      if (f->key == d.key) return;
    }
    auto f = std::make_unique<Flag>();
    f->key = d.key;
    f->type = d.type;
    std::string names = algo::FlagOf(d.key);
    for (const auto& alias : d.aliases) names += "," + alias;
    std::string help = d.help;
    if (!d.choices.empty()) {
      help += " {";
      for (size_t i = 0; i < d.choices.size(); ++i) help += (i ? "|" : "") + d.choices[i];
      help += "}";
    }
    std::string shown = algo::FormatSetting(default_value);
    if (d.type == algo::SettingType::kString) shown = std::get<std::string>(default_value);
    // The last of repeated flags wins, so that a wrapper script's defaults can be overridden.
    f->option = app->add_option(names, f->text, help)
                    ->type_name(algo::ToString(d.type))
                    ->default_str(shown)
                    ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast)
                    ->group(group);
    flags.push_back(std::move(f));
  }

  // The chosen algorithm's flags are shown in --help; the others' are there (hidden), so that
  // one given for another algorithm is refused with a message rather than as unknown.
  void Register(CLI::App* app, const std::string& chosen) {
    app->add_option("--config", config_file, "TOML file with settings (flags given override it)")
        ->check(CLI::ExistingFile);
    const RunConfig defaults;
    for (const auto& e : EngineSettingsTable().entries()) {
      Add(app, e.desc, e.get(defaults), "Run");
    }
    std::vector<const algo::Algorithm*> order;
    std::string names;
    for (const auto& a : algo::Algorithms()) {
      names += (names.empty() ? "" : ", ") + a.name;
      if (a.name == chosen) order.insert(order.begin(), &a);
      else order.push_back(&a);
    }
    for (const algo::Algorithm* a : order) {
      const auto s = a->defaults();
      const std::string group =
          a->name == chosen ? "Algorithm '" + a->name + "': " + a->summary : "";
      for (const auto& d : s->descs()) Add(app, d, s->Default(d.key), group);
    }
    app->add_flag("-q,--quiet", quiet, "only errors and the final summary")->group("Run");
    app->add_flag("-v,--verbose", verbose, "also a line per evaluation and checkpoint")
        ->group("Run");
    app->footer("Algorithms: " + names + ". `bsac train --algo NAME --help` lists NAME's settings.");
  }

  RunConfig Resolve() const {
    const Flag* algo_flag = nullptr;
    for (const auto& f : flags) {
      if (f->key == "algo" && f->option->count() > 0) algo_flag = f.get();
    }
    RunConfig c(algo_flag != nullptr ? algo_flag->text : "bsac");
    if (!config_file.empty()) ApplyToml(ReadText(config_file), config_file, c);
    if (algo_flag != nullptr) c.Set("algo", algo_flag->text, "--algo: ");
    for (const auto& f : flags) {
      if (f->option->count() == 0 || f.get() == algo_flag) continue;
      const std::string where = algo::FlagOf(f->key) + ": ";
      c.Set(f->key, algo::ParseSetting(f->type, f->text, where), where);
    }
    c.ResolveImplied();
    if (quiet) c.verbosity = 0;
    if (verbose) c.verbosity = 2;
    return c;
  }
};

int ListEnvs(std::ostream& out) {
  out << fmt::format("{:<26} {:>5} {:>4} {:>7} {:>5} {:>6}  {}\n", "task", "obs", "act", "dt",
                     "skip", "steps", "action bounds");
  for (const auto& name : vecenv::TaskNames()) {
    const vecenv::TaskSpec s = vecenv::GetTaskSpec(name);
    out << fmt::format("{:<26} {:>5} {:>4} {:>7.4f} {:>5} {:>6}  [{}, {}]\n", name, s.obs_size,
                       s.action_size, s.dt, s.frame_skip, s.max_episode_steps, s.action_low[0],
                       s.action_high[0]);
  }
  return 0;
}

}  // namespace

int RunCli(int argc, const char* const* argv, const vecenv::MujocoVersion& mujoco,
           std::ostream& out, std::ostream& err) {
  try {
    vecenv::CheckMujocoVersion(mujoco);
  } catch (const std::exception& e) {
    err << "bsac: " << e.what() << "\n";
    return 1;
  }
  try {
    kernels::ActiveIsa();  // BSAC_ISA naming a set this CPU lacks is refused before anything runs
  } catch (const std::exception& e) {
    err << "bsac: " << e.what() << "\n";
    return 2;
  }

  CLI::App app{"bsac: train Bayesian Soft Actor-Critic, SAC, TD3, DDPG and PPO on MuJoCo, on the CPU.",
               "bsac"};
  app.set_version_flag("-V,--version", [&] { return VersionText(mujoco); },
                       "Print the engine and MuJoCo versions and exit");
  app.require_subcommand(0, 1);

  CLI::App* train = app.add_subcommand("train", "Train BSAC (SAC: --bsn sac), TD3, DDPG or PPO (--algo) on a task");
  TrainFlags train_flags;
  // The algorithm named on the command line decides which settings --help shows.
  std::string chosen = "bsac";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--algo" && i + 1 < argc) chosen = argv[i + 1];
    if (arg.rfind("--algo=", 0) == 0) chosen = arg.substr(7);
  }
  train_flags.Register(train, chosen);

  CLI::App* resume = app.add_subcommand("resume", "Continue a run from its latest checkpoint");
  std::string resume_dir;
  int resume_threads = 0;
  resume->add_option("run", resume_dir, "run folder")->required();
  resume->add_option("--threads", resume_threads, "threads (default: as the run was started)");
  int64_t resume_steps = 0;
  resume->add_option("--steps", resume_steps,
                     "the run's budget: its env steps in total, not additional ones (default: "
                     "as planned); more extends a finished run as if planned that long")
      ->check(CLI::PositiveNumber);

  CLI::App* sweep = app.add_subcommand(
      "sweep", "Run a grid of training runs (settings x axes x variants), N at a time; the same "
               "command again continues it (docs/sweep.md)");
  SweepOptions sweep_options;
  std::string sweep_shard;
  sweep->add_option("grid", sweep_options.grid, "grid file (TOML)")->required()->check(CLI::ExistingFile);
  sweep->add_option("--out", sweep_options.out, "sweep folder (run folders, grid.toml, .sweep/)")
      ->required();
  sweep->add_option("--jobs", sweep_options.jobs, "runs at once, one thread each (0: one per core)")
      ->capture_default_str();
  sweep->add_flag("--list", sweep_options.list,
                  "print the runs, their states and the time they still need; runs and writes "
                  "nothing");
  sweep->add_flag("--retry-failed", sweep_options.retry_failed, "run failed runs again");
  sweep->add_option("--recorded", sweep_options.recorded,
                    "a folder of records (experiments/record.sh): runs recorded there as finished "
                    "with the grid's settings are not run again (repeatable)")
      ->allow_extra_args(false)
      ->check(CLI::ExistingDirectory);
  sweep->add_option("--runs", sweep_options.runs,
                    "take only runs whose name matches this shell pattern, e.g. 'dag*' "
                    "(repeatable; --list shows the names)")
      ->allow_extra_args(false);
  sweep->add_option("--shard", sweep_shard,
                    "i/N: take only runs k with k % N == i (several machines, a job array)");

  CLI::App* report = app.add_subcommand(
      "report", "Tables and pictures over the runs of folders (sweeps'), statistics over seeds");
  ReportOptions report_options;
  report->add_option("dirs", report_options.dirs,
                     "folders of run folders, reported together (the same run, settings and "
                     "seed, in two is refused); give them before the options")
      ->required()
      ->check(CLI::ExistingDirectory);
  report->add_option("--out", report_options.out, "report folder (default: the first DIR/report)");
  report->add_option("--grid", report_options.grids,
                     "grid file whose [[reference]] and [[comparison]] tables to use; repeat "
                     "for several (default: each DIR/grid.toml)")
      ->allow_extra_args(false)  // one file per --grid: `--grid G DIR2` keeps DIR2 a folder
      ->check(CLI::ExistingFile);
  report->add_option("--budgets", report_options.budgets,
                     "env-step budgets of the tables (default: 100k, 300k, 1M, 3M and the runs' "
                     "planned steps)");
  report->add_option("--episodes", report_options.episodes,
                     "training episodes at which to tabulate the training-episode average (the "
                     "paper's axis), besides those of the grid's published figures")
      ->check(CLI::PositiveNumber);
  report->add_flag("--partial", report_options.partial,
                   "summarise a group with seeds short of a budget over those that reached it "
                   "(its seeds column says how many), to look at a grid still running");

  CLI::App* plot = app.add_subcommand("plot", "Draw the learning curves of runs on one picture");
  std::vector<std::string> plot_runs;
  std::string plot_out = "learning_curves.png", plot_title = "evaluation return";
  plot->add_option("runs", plot_runs, "run folders (runs of the same task and BSN are averaged)")
      ->required()
      ->check(CLI::ExistingDirectory);
  plot->add_option("-o,--out", plot_out, "PNG file")->capture_default_str();
  plot->add_option("--title", plot_title, "title")->capture_default_str();

  CLI::App* eval = app.add_subcommand("eval", "Evaluate a checkpoint's deterministic policy");
  std::string eval_checkpoint, eval_env;
  int eval_episodes = 10, eval_threads = 0;
  uint64_t eval_seed = 0;
  eval->add_option("checkpoint", eval_checkpoint, "checkpoint file (.h5)")->required()->check(CLI::ExistingFile);
  eval->add_option("--episodes", eval_episodes, "episodes")->capture_default_str();
  eval->add_option("--env", eval_env, "task (default: the checkpoint's)");
  eval->add_option("--seed", eval_seed, "seed of the episodes' reset noise")->capture_default_str();
  eval->add_option("--threads", eval_threads, "threads (0: all cores)");

  CLI::App* rollout = app.add_subcommand("rollout", "Record a trajectory file (HDF5, bsac-rollout)");
  RolloutOptions rollout_options;
  rollout->add_option("--env", rollout_options.env, "task (default with --checkpoint: its task)");
  rollout->add_option("--steps", rollout_options.steps, "env steps")->capture_default_str();
  rollout->add_option("--seed", rollout_options.seed, "seed")->capture_default_str();
  rollout->add_option("--out", rollout_options.out, "output file (.h5)")->required();
  rollout->add_option("--checkpoint", rollout_options.checkpoint,
                      "drive the env by this checkpoint's policy (default: uniform random actions)")
      ->check(CLI::ExistingFile);
  rollout->add_flag("--deterministic", rollout_options.deterministic, "policy mean instead of samples");

  CLI::App* envs = app.add_subcommand("envs", "List the tasks with their sizes");

  CLI::App* bench = app.add_subcommand(
      "bench", "Throughput of this machine: pool vs raw MuJoCo, updates/s and GFLOP/s against the "
               "FMA peak, actor latency, end-to-end training rate");
  BenchOptions bench_options;
  bench->add_flag("--quick", bench_options.quick, "Hopper rows only, shorter measurements (~10 s)");
  bench->add_option("--seconds", bench_options.seconds, "seconds per measured row (default 1, quick 0.25)")
      ->check(CLI::PositiveNumber);
  bench->add_option("--threads", bench_options.threads, "threads of the multi-threaded rows (0: all cores)")
      ->check(CLI::NonNegativeNumber);
  bench->add_option("--e2e-steps", bench_options.e2e_steps,
                    "learning steps of the end-to-end row (default 3000, quick 400)")
      ->check(CLI::NonNegativeNumber);
  bench->add_option("--json", bench_options.json, "JSON file of the figures")->capture_default_str();
  bench->add_option("--csv", bench_options.csv, "CSV file of the figures")->capture_default_str();

  CLI::App* bsn = app.add_subcommand("bsn", "BSN specifications");
  bsn->require_subcommand(1);
  CLI::App* bsn_show = bsn->add_subcommand("show", "Print a spec as text or Graphviz dot");
  std::string bsn_name;
  std::string bsn_env;
  int bsn_actions = 0;
  bool bsn_dot = false;
  bsn_show->add_option("spec", bsn_name, "preset name or TOML file")->required();
  bsn_show->add_option("--env", bsn_env, "task whose action size the spec is checked against");
  bsn_show->add_option("--actions", bsn_actions, "action size (instead of --env)");
  bsn_show->add_flag("--dot", bsn_dot, "Graphviz dot instead of text");
  CLI::App* bsn_list = bsn->add_subcommand("list", "List the presets");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForVersion&) {
    out << VersionText(mujoco);
    return 0;
  } catch (const CLI::ParseError& e) {
    // CLI11 sends --help to stdout (exit 0) and real errors to stderr; every input error exits
    // 2, as those found after parsing do.
    return app.exit(e, out, err) == 0 ? 0 : 2;
  }

  try {
    if (*train) {
      Trainer trainer(train_flags.Resolve(), stdout);
      return trainer.Run();
    }
    if (*resume) return Trainer::Resume(resume_dir, stdout, resume_threads, resume_steps);
    if (*report) {
      const std::string written = WriteReport(report_options);
      out << "bsac: wrote " << written << "\n";
      return 0;
    }
    if (*sweep) {
      if (!sweep_shard.empty()) ParseShard(sweep_shard, sweep_options);
      return RunSweep(sweep_options, out, err);
    }
    if (*plot) {
      PlotSeriesPng(GroupRuns(plot_runs), plot_title, plot_out);
      out << "bsac: wrote " << plot_out << "\n";
      return 0;
    }
    if (*envs) return ListEnvs(out);
    if (*bench) return RunBench(bench_options, out, err);
    if (*eval) {
      const EvalResult r = EvaluateCheckpoint(eval_checkpoint, eval_episodes, eval_env, eval_seed, eval_threads);
      out << fmt::format("return {:.2f} +- {:.2f} (min {:.2f}, max {:.2f}) over {} episodes, mean length {:.1f}\n",
                         r.mean, r.std, r.min, r.max, eval_episodes, r.mean_length);
      return 0;
    }
    if (*rollout) {
      const int64_t episodes = RunRollout(rollout_options);
      out << "bsac: wrote " << rollout_options.steps << " steps (" << episodes
          << " finished episodes) to " << rollout_options.out << "\n";
      return 0;
    }
    if (*bsn_list) {
      for (const auto& n : algo::BsnPresetNames()) out << n << "\n";
      return 0;
    }
    if (*bsn_show) {
      int actions = bsn_actions;
      if (!bsn_env.empty()) actions = vecenv::GetTaskSpec(bsn_env).action_size;
      if (actions <= 0) actions = algo::BsnPresetActionSize(bsn_name);  // presets know their task
      if (actions <= 0) {
        err << "bsac: give --env TASK or --actions N to check '" << bsn_name << "' against\n";
        return 2;
      }
      const algo::BsnSpec spec = algo::LoadBsn(bsn_name, actions);
      out << (bsn_dot ? spec.ToDot() : spec.ToText());
      return 0;
    }
  } catch (const std::exception& e) {
    err << "bsac: " << e.what() << "\n";
    return 2;
  }
  out << app.help();
  return 0;
}

}  // namespace bsac::engine
