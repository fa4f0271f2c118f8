#include "engine/trainer.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <time.h>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "algo/registry.h"
#include "algo/shard_arena.h"
#include "algo/replay.h"
#include "engine/checkpoint.h"
#include "engine/checkpoint_keeper.h"
#include "engine/metrics.h"
#include "engine/plot.h"
#include "engine/progress.h"
#include "engine/provenance.h"
#include "engine/replay_io.h"
#include "engine/signals.h"
#include "engine/trainer_state.h"
#include "io/h5_file.h"
#include "vecenv/mujoco_version.h"
#include "vecenv/pool.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The process's CPU time, every thread: what a run costs, which a paused (SIGSTOP) or crowded
// run's wall time overstates.
double CpuNow() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The newest checkpoint file of a run folder, or "none" (for messages).
std::string LatestCheckpointName(const fs::path& dir) {
  const auto latest = CheckpointKeeper::Latest((dir / "checkpoints").string());
  return latest ? *latest : std::string("none (no checkpoint was written yet)");
}

// Replay dumps carry their step in their name (replay-<step>.h5). A dump is written before its
// checkpoint, and the older dumps are removed only once that checkpoint is on disk: a run killed
// at any moment keeps a dump that matches its newest checkpoint. (Folders of older versions
// hold one "replay.h5".)
fs::path ReplayDumpPath(const fs::path& dir, int64_t step) {
  return dir / "checkpoints" / fmt::format("replay-{}.h5", step);
}

std::vector<fs::path> ReplayDumps(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir / "checkpoints", ec)) {
    const std::string name = entry.path().filename().string();
    if (name == "replay.h5" || (name.rfind("replay-", 0) == 0 && entry.path().extension() == ".h5")) {
      out.push_back(entry.path());
    }
  }
  return out;
}

// Removes every replay dump of the run folder but `keep`.
void RemoveOtherDumps(const fs::path& dir, const fs::path& keep) {
  std::error_code ec;
  for (const fs::path& p : ReplayDumps(dir)) {
    if (p != keep) fs::remove(p, ec);
  }
}

std::vector<std::string> ColumnNames(const algo::Learner& learner) {
  std::vector<std::string> names;
  for (const auto& c : learner.MetricColumns()) names.push_back(c.name);
  return names;
}

}  // namespace

struct Trainer::State {
  RunConfig config;
  std::FILE* log;
  vecenv::TaskSpec spec;
  ActionBounds bounds;
  const algo::Algorithm* algorithm = nullptr;
  algo::LearnerContext context;
  std::unique_ptr<vecenv::Pool> pool;
  std::unique_ptr<algo::Learner> learner;
  std::unique_ptr<MetricsFile> metrics;
  std::unique_ptr<Progress> progress;
  std::unique_ptr<CheckpointKeeper> keeper;

  // Counters (saved in checkpoints; updates are the learner's).
  int64_t step = 0;          // env steps done, all envs together
  int64_t episodes = 0;      // training episodes finished
  int64_t evals = 0;         // evaluations done
  double wall_offset = 0;    // seconds spent in earlier sessions of this run
  double cpu_offset = 0;     // CPU seconds of earlier sessions (NaN: not counted by one of them)
  double last_train_return = NAN, last_eval_return = NAN;
  Trainer::Throughput throughput;  // this session's learning phase

  // This session: its start and the rates over the last second or so.
  double start = 0, cpu_start = 0, rate_time = 0, env_rate = 0, update_rate = 0;
  int64_t rate_steps = 0, rate_updates = 0;

  // Buffers of one iteration.
  std::vector<float> obs, action, env_action;
  std::vector<uint8_t> terminated;

  fs::path dir() const { return config.out; }
  double wall() const { return wall_offset + Now() - start; }
  double cpu() const { return cpu_offset + CpuNow() - cpu_start; }
  MetricsRow Row(const char* kind) const {
    MetricsRow row;
    row.kind = kind;
    row.step = step;
    row.wall_seconds = wall();
    row.cpu_seconds = cpu();
    row.episode = episodes;
    row.learner = learner->Metrics();
    row.updates_per_second = update_rate;
    row.env_steps_per_second = env_rate;
    return row;
  }
  ProgressState Snapshot() const {
    return ProgressState{step, config.steps, env_rate, update_rate, last_train_return,
                         last_eval_return, wall()};
  }
};

Trainer::Trainer(RunConfig config, std::FILE* log, const std::string& structure_toml)
    : s_(std::make_unique<State>()) {
  config.Validate();
  s_->config = std::move(config);
  s_->log = log;
  const RunConfig& c = s_->config;
  s_->spec = vecenv::GetTaskSpec(c.env);  // throws for an unknown task, listing the known ones
  s_->bounds = ActionBounds(s_->spec);
  s_->algorithm = &algo::FindAlgorithm(c.algo);
  algo::LearnerContext& ctx = s_->context;
  ctx.obs_size = s_->spec.obs_size;
  ctx.action_size = s_->spec.action_size;
  ctx.action_scale = s_->bounds.half;
  ctx.num_envs = c.envs;
  ctx.threads = c.ResolvedThreads();
  algo::ShardArena::SetAdaptiveDefault(c.adapt_threads);
  ctx.seed = c.seed;
  ctx.structure_toml = structure_toml;
  ctx.total_steps = c.steps;
  s_->algorithm->check(c.learner(), ctx);
  s_->progress = std::make_unique<Progress>(log, c.verbosity, c.log_every_seconds);
}

Trainer::~Trainer() = default;

const Trainer::Throughput& Trainer::throughput() const { return s_->throughput; }

const RunConfig& Trainer::config() const { return s_->config; }

// Pool, learner and buffers for the configuration (fresh state).
void Trainer::Build() {
  State& s = *s_;
  const RunConfig& c = s.config;
  s.pool = std::make_unique<vecenv::Pool>(
      vecenv::PoolOptions{c.env, c.envs, c.ResolvedThreads(), 0, c.seed});
  s.learner = s.algorithm->create(c.learner(), s.context);
  const size_t ea = size_t(c.envs) * s.spec.action_size;
  s.action.assign(ea, 0.0f);
  s.env_action.assign(ea, 0.0f);
  s.obs.assign(size_t(c.envs) * s.spec.obs_size, 0.0f);
  s.terminated.assign(c.envs, 0);
}

void Trainer::OpenOutputs() {
  State& s = *s_;
  s.metrics = std::make_unique<MetricsFile>((s.dir() / "metrics.csv").string(),
                                            ColumnNames(*s.learner), std::isfinite(s.cpu_offset));
  s.keeper = std::make_unique<CheckpointKeeper>((s.dir() / "checkpoints").string(),
                                                s.config.keep_checkpoints);
}

void Trainer::NoteSession(const std::string& action) {
  State& s = *s_;
  std::string note;
  try {
    note = RecordSession(s.dir(), action, s.step, s.config.steps, s.config.ResolvedThreads());
  } catch (const std::exception& e) {
    note = fmt::format("bsac: the session is not recorded: {}", e.what());  // training goes on
  }
  if (!note.empty()) s.progress->Message(note, 0);
  if (const std::string blas = BlasOverrideNote(); !blas.empty()) s.progress->Message(blas);
}

int Trainer::Run() {
  State& s = *s_;
  const RunConfig& c = s.config;
  std::error_code ec;
  if (fs::exists(s.dir() / "metrics.csv") || fs::exists(s.dir() / "config.toml")) {
    throw std::invalid_argument("run folder " + c.out + " already holds a run; continue it with `bsac resume " +
                                c.out + "` or choose another --out");
  }
  fs::create_directories(s.dir(), ec);
  if (ec) throw std::invalid_argument("cannot create run folder " + c.out + ": " + ec.message());
  {
    // The resolved configuration goes in first: it is also the test that the folder is writable.
    const fs::path path = s.dir() / "config.toml";
    std::ofstream out(path);
    out << ToToml(c);
    out.flush();
    if (!out) {
      fs::remove(path, ec);
      throw std::invalid_argument("cannot write into run folder " + c.out);
    }
  }
  Build();
  const std::string structure = s.learner->StructureToml();
  if (!structure.empty()) std::ofstream(s.dir() / "bsn.toml") << structure;
  OpenOutputs();
  NoteSession("train");
  s.pool->Reset();
  std::copy(s.pool->obs().begin(), s.pool->obs().end(), s.obs.begin());
  s.progress->Message(fmt::format("bsac: training {} on {}, {} steps, seed {}, {} env(s), {} "
                                  "thread(s); run folder {}",
                                  s.learner->Summary(), c.env, c.steps, c.seed, c.envs,
                                  c.ResolvedThreads(), c.out));
  return Loop();
}

int Trainer::Loop() {
  State& s = *s_;
  InstallStopSignals();
  s.start = s.rate_time = Now();
  s.cpu_start = CpuNow();
  s.rate_steps = s.step;
  s.rate_updates = s.learner->updates();
  try {
    return Iterate();
  } catch (const WriteFailure& e) {
    return WriteFailed(e.what());
  }
}

int Trainer::Iterate() {
  State& s = *s_;
  const RunConfig& c = s.config;
  while (s.step < c.steps) {
    const bool learning = s.step >= s.learner->learning_starts();
    const double iteration_start = learning ? Now() : 0.0;
    const int64_t updates_before = s.learner->updates();
    Collect();
    const double learn_start = learning ? Now() : 0.0;
    if (!Learn()) return kExitDiverged;
    if (learning) {
      const double end = Now();
      s.throughput.seconds += end - iteration_start;
      s.throughput.learn_seconds += end - learn_start;
      s.throughput.env_steps += c.envs;
      s.throughput.updates += s.learner->updates() - updates_before;
    }
    RecordEpisodes();

    const double now = Now();
    if (now - s.rate_time >= 1.0) {
      s.env_rate = (s.step - s.rate_steps) / (now - s.rate_time);
      s.update_rate = (s.learner->updates() - s.rate_updates) / (now - s.rate_time);
      s.rate_time = now;
      s.rate_steps = s.step;
      s.rate_updates = s.learner->updates();
    }

    const bool last = s.step >= c.steps;
    if (s.step / c.eval_every > s.evals || last) {
      if (s.step / c.eval_every > s.evals) s.evals = s.step / c.eval_every;
      if (!EvaluateAndSave()) return kExitDiverged;
    }
    s.progress->Update(s.Snapshot());
    if (StopRequested() && !last) return Stop();
  }
  return Finish();
}

void Trainer::Collect() {
  State& s = *s_;
  const RunConfig& c = s.config;
  s.learner->Explore(s.obs.data(), c.envs, s.step, s.action.data());
  s.bounds.ToEnv(s.action.data(), s.env_action.data(), s.action.size());
  s.pool->Step(s.env_action);
  for (int e = 0; e < c.envs; ++e) {
    s.terminated[e] =
        s.pool->terminated()[e] || (c.truncation_as_termination && s.pool->truncated()[e]);
  }
  algo::Transitions t;
  t.obs = s.obs.data();
  t.action = s.action.data();
  t.reward = s.pool->reward().data();
  t.terminated = s.terminated.data();
  t.truncated = s.pool->truncated().data();
  t.final_obs = s.pool->final_obs().data();
  t.next_obs = s.pool->obs().data();
  s.learner->Observe(t);
  std::copy(s.pool->obs().begin(), s.pool->obs().end(), s.obs.begin());
  s.step += c.envs;
}

bool Trainer::Learn() {
  State& s = *s_;
  s.learner->Learn(s.step);
  const std::string which = s.learner->Diverged();
  if (which.empty()) return true;
  const auto cols = s.learner->MetricColumns();
  const auto values = s.learner->Metrics();
  double value = 0;
  for (size_t i = 0; i < cols.size(); ++i) {
    if (cols[i].name == which) value = values[i];
  }
  s.progress->Finish();
  s.progress->Message(fmt::format(
      "bsac: training diverged at step {} (update {}): {} is {}. Stopped without writing a "
      "checkpoint; the last good one is {}. Try smaller learning rates or gradient clipping "
      "(`bsac train --help` lists them).",
      s.step, s.learner->updates(), which, value, LatestCheckpointName(s.dir())), 0);
  return false;
}

void Trainer::RecordEpisodes() {
  State& s = *s_;
  for (int e = 0; e < s.config.envs; ++e) {
    if (!s.pool->terminated()[e] && !s.pool->truncated()[e]) continue;
    ++s.episodes;
    s.last_train_return = s.pool->episode_return()[e];
    MetricsRow row = s.Row("train");
    row.value = s.last_train_return;
    row.length = s.pool->episode_length()[e];
    s.metrics->Write(row);
  }
}

bool Trainer::EvaluateAndSave() {
  State& s = *s_;
  const RunConfig& c = s.config;
  const std::string bad = s.learner->NonFiniteNetwork();
  if (!bad.empty()) {
    s.progress->Finish();
    s.progress->Message(fmt::format(
        "bsac: training diverged at step {}: the {} parameters hold NaN or infinity. Stopped "
        "without writing a checkpoint; the last good one is {}.",
        s.step, bad, LatestCheckpointName(s.dir())), 0);
    return false;
  }
  if (c.eval_episodes > 0) {
    const EvalResult r = EvaluatePolicy(*s.learner, c.env, c.eval_episodes, c.ResolvedThreads(),
                                        EvalPoolSeed(c.seed, s.evals));
    s.last_eval_return = r.mean;
    MetricsRow row = s.Row("eval");
    row.value = r.mean;
    row.length = r.mean_length;
    row.eval_std = r.std;
    row.eval_min = r.min;
    row.eval_max = r.max;
    s.metrics->Write(row);
    s.progress->Message(fmt::format("eval at step {}: return {:.1f} +- {:.1f} (min {:.1f}, max "
                                    "{:.1f}) over {} episodes, length {:.0f}",
                                    s.step, r.mean, r.std, r.min, r.max, c.eval_episodes,
                                    r.mean_length),
                        2);
  }
  Checkpoint();
  try {
    PlotRun(s.dir().string(),
            fmt::format("{} {} seed {}", c.env, s.algorithm->label(c.learner()), c.seed),
            (s.dir() / "learning_curve.png").string());
  } catch (const std::exception& e) {
    s.progress->Message(fmt::format("bsac: warning: {}", e.what()), 1);
  }
  return true;
}

int Trainer::Stop() {
  State& s = *s_;
  Checkpoint();
  s.progress->Finish();
  s.progress->Message(fmt::format("bsac: stopped by signal {} at step {}; checkpoint written. "
                                  "Continue with: bsac resume {}",
                                  StopSignal(), s.step, s.config.out), 0);
  return kExitDone;
}

int Trainer::Finish() {
  State& s = *s_;
  s.progress->Update(s.Snapshot(), true);
  s.progress->Finish();
  s.progress->Message(
      fmt::format("bsac: done, {} env steps, {} updates, last evaluation {}. Results in {}: "
                  "metrics.csv, learning_curve.png, checkpoints/",
                  s.step, s.learner->updates(),
                  std::isfinite(s.last_eval_return) ? fmt::format("{:.1f}", s.last_eval_return)
                                                    : "-",
                  s.config.out),
      0);
  return kExitDone;
}

void Trainer::Checkpoint() {
  State& s = *s_;
  const RunConfig& c = s.config;
  TrainerState st;
  st.step = s.step;
  st.episodes = s.episodes;
  st.updates = s.learner->updates();
  st.evals = s.evals;
  st.wall_seconds = s.wall();
  st.cpu_seconds = s.cpu();
  st.last_train_return = s.last_train_return;
  st.last_eval_return = s.last_eval_return;
  st.metrics = s.learner->Metrics();
  st.obs = s.obs;
  for (int e = 0; e < c.envs; ++e) st.snapshots.push_back(s.pool->env(e).Snapshot());

  CheckpointInfo info;
  info.task_id = c.env;
  info.action_low = s.spec.action_low;
  info.action_high = s.spec.action_high;
  info.config_toml = ToToml(c);
  info.step = s.step;
  info.episode = s.episodes;
  info.eval_return = s.last_eval_return;
  info.trainer_state = EncodeTrainerState(st);
  info.mujoco_version = vecenv::FormatMujocoVersion(vecenv::CurrentMujocoVersion().library);
  // The replay dump first, the older ones last (ReplayDumpPath).
  algo::ReplayBuffer* replay = s.learner->replay();
  const bool dump = c.save_replay && replay != nullptr;
  const fs::path dump_path = ReplayDumpPath(s.dir(), s.step);
  std::string path;
  try {
    if (dump) SaveReplayDump(dump_path.string(), *replay);
    path = s.keeper->Save(*s.learner, info);
  } catch (const std::exception& e) {
    throw WriteFailure(fmt::format("the checkpoint of step {}: {}", s.step, e.what()));
  }
  if (dump) RemoveOtherDumps(s.dir(), dump_path);
#if defined(__GLIBC__)
  // The dump and the checkpoint allocate and free HDF5's buffers and deflate's scratch, several
  // MB below glibc's mmap threshold: hand the freed heap back, so that a long run's resident
  // memory does not keep the high-water mark of its largest write (docs/reliability.md, soak).
  malloc_trim(0);
#endif
  s.progress->Message("checkpoint " + path, 2);
}

int Trainer::WriteFailed(const std::string& what_in) {
  State& s = *s_;
  // HDF5's messages end in a dump of the failed write call; its errno text is what matters.
  std::string what = what_in;
  const size_t at = what.find(": time = "), msg = what.find("error message = '");
  if (at != std::string::npos && msg != std::string::npos) {
    const size_t end = what.find('\'', msg + 17);
    what = what.substr(0, at) + ": " + what.substr(msg + 17, end - msg - 17);
  }
  s.progress->Finish();
  s.progress->Message(fmt::format(
      "bsac: cannot write {}. Stopped at step {}; the last checkpoint on disk, {}, is intact. "
      "Free space (or make {} writable) and continue with: bsac resume {}",
      what, s.step, LatestCheckpointName(s.dir()), s.config.out, s.config.out), 0);
  return kExitWriteFailed;
}

void Trainer::Restore(const std::string& checkpoint) {
  State& s = *s_;
  const RunConfig& c = s.config;
  CheckpointInfo info;
  LoadCheckpoint(checkpoint, *s.learner, &info, c.env);
  const TrainerState st = DecodeTrainerState(info.trainer_state, ColumnNames(*s.learner), checkpoint);
  if (st.obs.size() != s.obs.size() || st.snapshots.size() != static_cast<size_t>(c.envs)) {
    throw std::runtime_error(checkpoint + ": trainer state does not match the run's env count");
  }
  s.step = st.step;
  s.episodes = st.episodes;
  s.evals = st.evals;
  s.wall_offset = st.wall_seconds;
  s.cpu_offset = st.cpu_seconds;
  s.last_train_return = st.last_train_return;
  s.last_eval_return = st.last_eval_return;
  s.learner->set_updates(st.updates);
  s.learner->SetMetrics(st.metrics);
  s.obs = st.obs;
  s.pool->Reset();
  for (int e = 0; e < c.envs; ++e) s.pool->env(e).Restore(st.snapshots[e]);
}

int Trainer::Resume(const std::string& run_dir, std::FILE* log, int threads_override,
                    int64_t steps) {
  const fs::path dir(run_dir);
  const fs::path config_path = dir / "config.toml";
  if (!fs::exists(config_path)) {
    throw std::invalid_argument(run_dir + " is not a run folder (no config.toml)");
  }
  RunConfig config;
  ApplyToml(ReadFile(config_path.string()), config_path.string(), config);
  // The newest checkpoint that reads: after a crash of the machine (not of the writer, whose
  // writes are atomic) the newest file may be damaged.
  const std::vector<std::string> all = CheckpointKeeper::List((dir / "checkpoints").string());
  if (all.empty()) throw std::invalid_argument("run " + run_dir + " has no checkpoint to resume from");
  std::optional<std::string> latest;
  CheckpointInfo latest_info;
  for (auto it = all.rbegin(); it != all.rend() && !latest; ++it) {
    try {
      latest_info = ReadCheckpointInfo(*it);
      latest = *it;
    } catch (const std::exception& e) {
      std::fprintf(log, "bsac: skipping %s: %s\n", it->c_str(), e.what());
    }
  }
  if (!latest) {
    throw std::runtime_error("run " + run_dir + ": none of its " + std::to_string(all.size()) +
                             " checkpoints can be read");
  }

  const RunConfig kept = config;  // config.toml as it is, for rewriting its budget
  config.out = run_dir;
  if (threads_override > 0) config.threads = threads_override;
  const int64_t planned = config.steps;
  if (steps > 0) config.steps = steps;
  // The loop ends at the first multiple of envs at or past the budget.
  const int64_t last = (config.steps + config.envs - 1) / config.envs * config.envs;
  if (latest_info.step > last) {
    throw std::invalid_argument(fmt::format(
        "run {} is at step {} (its latest checkpoint), past the {} steps {}; give at least {}",
        run_dir, latest_info.step, config.steps,
        steps > 0 ? "asked for" : "its config.toml plans", latest_info.step));
  }
  {
    // The settings the checkpoint was made under (config.toml may have been edited since); a
    // checkpoint whose configuration no longer reads is judged by config.toml.
    RunConfig made;
    try {
      ApplyToml(latest_info.config_toml, *latest, made);
    } catch (const std::exception&) {
      made = config;
      made.steps = planned;
    }
    const std::string bound = algo::BudgetBound(made.algo, made.learner());
    if (made.steps != config.steps && !bound.empty()) {
      throw std::invalid_argument(fmt::format(
          "run {} was made for {} steps and cannot continue to {}: {}. Train a new run with "
          "--steps {}", run_dir, made.steps, config.steps, bound, config.steps));
    }
  }

  Trainer t(config, log, latest_info.bsn_toml);
  State& s = *t.s_;
  t.Build();
  t.Restore(*latest);
  bool exact = false;
  algo::ReplayBuffer* replay = s.learner->replay();
  if (replay == nullptr) {
    exact = true;  // nothing to restore beyond the checkpoint
  } else {
    for (const fs::path& dump : {ReplayDumpPath(dir, s.step), dir / "checkpoints" / "replay.h5"}) {
      if (!fs::exists(dump)) continue;
      algo::ReplayBuffer loaded;
      try {
        loaded = LoadReplayDump(dump.string(), *replay);
      } catch (const std::exception& e) {
        s.progress->Message(fmt::format("bsac: not using the replay dump {}", e.what()));
        continue;
      }
      if (loaded.added() == s.step) {
        *replay = std::move(loaded);
        exact = true;
        // Dumps of other steps (a checkpoint that was never written, or was damaged) are of no
        // further use.
        RemoveOtherDumps(dir, dump);
        break;
      }
    }
  }
  // Rows written after the checkpoint (by a run that was killed or could not write its next
  // checkpoint) are written again by this session.
  try {
    // A writer killed while rewriting metrics.csv leaves its temporary in the run folder (the
    // checkpoints folder's are removed by the CheckpointKeeper).
    io::RemoveStaleTemporaries(dir.string());
    if (config.steps != planned) {
      // The new budget is the run's from now on: a later plain `bsac resume`, the sweep and the
      // report read it there.
      RunConfig budget = kept;
      budget.steps = config.steps;
      try {
        io::AtomicWriteText(config_path.string(), ToToml(budget));
      } catch (const std::exception& e) {
        throw WriteFailure(fmt::format("{} with the budget of {} steps ({}); it still plans {}, "
                                       "so give --steps {} again", config_path.string(),
                                       config.steps, e.what(), planned, config.steps));
      }
    }
    TruncateMetricsAfter((dir / "metrics.csv").string(), s.step);
    t.OpenOutputs();
  } catch (const WriteFailure& e) {
    return t.WriteFailed(e.what());  // exit 4, as when a running session cannot write
  }
  t.NoteSession("resume");
  s.progress->Message(fmt::format(
      "bsac: resuming {} from {} at step {} of {}{}{}", run_dir, *latest, s.step, config.steps,
      config.steps != planned ? fmt::format(" (planned {} until now)", planned) : "",
      replay == nullptr ? " (the checkpoint holds the learner's whole state: the run continues "
                          "exactly)"
      : exact ? " (with its replay dump: the run continues exactly)"
              : " (without a matching replay dump: the replay starts empty, so the run will "
                "differ from an uninterrupted one)"));
  return t.Loop();
}

}  // namespace bsac::engine
