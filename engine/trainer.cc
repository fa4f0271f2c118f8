#include "engine/trainer.h"

#include <fmt/format.h>

#include <chrono>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "algo/bsac.h"
#include "algo/replay.h"
#include "engine/checkpoint.h"
#include "engine/metrics.h"
#include "engine/plot.h"
#include "engine/progress.h"
#include "engine/signals.h"
#include "kernels/rng.h"
#include "vecenv/pool.h"
#include "vecenv/mujoco_version.h"
#include "vecenv/registry.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;

// Stream ids of the trainer's random draws (the learner uses its own, by update index).
constexpr uint64_t kRandomActionStream = 0x52414e44;  // warm-up actions, by step
constexpr uint64_t kPolicyStreamBase = 1ull << 40;    // exploration noise of step t: base + t
constexpr uint64_t kEvalSeedMix = 0x9e3779b97f4a7c15ull;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool AllFinite(const kernels::ParamArena& a) {
  const float* p = a.data();
  for (int64_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(p[i])) return false;
  }
  return true;
}

}  // namespace

// The newest checkpoint file of a run folder, or "none" (for messages).
std::string LatestCheckpointName(const std::filesystem::path& dir);

struct Trainer::State {
  RunConfig config;
  std::FILE* log;
  vecenv::TaskSpec spec;
  algo::BsnSpec bsn;
  std::unique_ptr<vecenv::Pool> pool;
  std::unique_ptr<algo::BsacLearner> learner;
  std::unique_ptr<algo::ReplayBuffer> replay;
  std::unique_ptr<MetricsFile> metrics;
  std::unique_ptr<Progress> progress;
  std::vector<float> center, half;  // action = center + half * a

  // Counters (saved in checkpoints).
  int64_t step = 0;          // env steps done, all envs together
  int64_t episodes = 0;      // training episodes finished
  int64_t updates = 0;       // gradient updates done
  int64_t evals = 0;         // evaluations done
  double wall_offset = 0;    // seconds spent in earlier sessions of this run
  Trainer::Throughput throughput;  // this session's learning phase
  double last_train_return = NAN, last_eval_return = NAN, best_eval = -INFINITY;
  algo::UpdateStats last_stats;

  std::unique_ptr<CheckpointKeeper> keeper;

  // Buffers of one iteration.
  std::vector<float> obs, action, env_action;
  algo::ReplayBatch batch;

  fs::path dir() const { return config.out; }
};

std::string LatestCheckpointName(const std::filesystem::path& dir) {
  const auto latest = CheckpointKeeper::Latest((dir / "checkpoints").string());
  return latest ? *latest : std::string("none (no checkpoint was written yet)");
}

Trainer::Trainer(RunConfig config, std::FILE* log, const std::string& bsn_toml)
    : s_(std::make_unique<State>()) {
  config.Validate();
  s_->config = std::move(config);
  s_->log = log;
  const RunConfig& c = s_->config;
  s_->spec = vecenv::GetTaskSpec(c.env);  // throws for an unknown task, listing the known ones
  s_->bsn = bsn_toml.empty() ? algo::LoadBsn(c.bsn, s_->spec.action_size)
                             : algo::ParseBsnToml(bsn_toml, s_->spec.action_size, c.bsn);
  for (int a = 0; a < s_->spec.action_size; ++a) {
    s_->center.push_back(static_cast<float>((s_->spec.action_high[a] + s_->spec.action_low[a]) / 2));
    s_->half.push_back(static_cast<float>((s_->spec.action_high[a] - s_->spec.action_low[a]) / 2));
  }
  s_->progress = std::make_unique<Progress>(log, c.verbosity, c.log_every_seconds);
}

Trainer::~Trainer() = default;

const Trainer::Throughput& Trainer::throughput() const { return s_->throughput; }

const RunConfig& Trainer::config() const { return s_->config; }

EvalResult Trainer::Evaluate(int episodes, uint64_t eval_index) {
  EvalResult r;
  if (episodes <= 0) return r;
  const RunConfig& c = s_->config;
  vecenv::Pool eval({c.env, episodes, c.ResolvedThreads(), 0, c.seed ^ (kEvalSeedMix * (eval_index + 1))});
  eval.Reset();
  const int a = s_->spec.action_size;
  std::vector<float> act(size_t(episodes) * a), env_act(act.size());
  std::vector<uint8_t> done(episodes, 0);
  r.returns.assign(episodes, 0.0);
  r.lengths.assign(episodes, 0.0);
  int remaining = episodes;
  while (remaining > 0) {
    s_->learner->Act(eval.obs().data(), episodes, /*deterministic=*/true, 0, act.data());
    for (size_t i = 0; i < act.size(); ++i) env_act[i] = s_->center[i % a] + s_->half[i % a] * act[i];
    eval.Step(env_act);
    for (int i = 0; i < episodes; ++i) {
      if (!done[i] && (eval.terminated()[i] || eval.truncated()[i])) {
        done[i] = 1;
        --remaining;
        r.returns[i] = eval.episode_return()[i];
        r.lengths[i] = eval.episode_length()[i];
      }
    }
  }
  r.min = r.max = r.returns[0];
  for (int i = 0; i < episodes; ++i) {
    r.mean += r.returns[i] / episodes;
    r.mean_length += r.lengths[i] / episodes;
    r.min = std::min(r.min, r.returns[i]);
    r.max = std::max(r.max, r.returns[i]);
  }
  for (double v : r.returns) r.std += (v - r.mean) * (v - r.mean) / episodes;
  r.std = std::sqrt(r.std);
  return r;
}

// Builds pool, learner and replay for the configuration (fresh state).
static void Build(Trainer::State& s) {
  const RunConfig& c = s.config;
  const int threads = c.ResolvedThreads();
  s.pool = std::make_unique<vecenv::Pool>(vecenv::PoolOptions{c.env, c.envs, threads, 0, c.seed});
  s.learner = std::make_unique<algo::BsacLearner>(s.bsn, s.spec.obs_size, s.half, c.LearnerConfig(), threads);
  s.replay = std::make_unique<algo::ReplayBuffer>(c.replay_capacity, s.spec.obs_size, s.spec.action_size, c.envs);
  const size_t ea = size_t(c.envs) * s.spec.action_size;
  s.action.assign(ea, 0.0f);
  s.env_action.assign(ea, 0.0f);
  s.obs.assign(size_t(c.envs) * s.spec.obs_size, 0.0f);
}

static void OpenOutputs(Trainer::State& s) {
  std::vector<std::string> names;
  for (const auto& n : s.bsn.nodes()) names.push_back(n.name);
  const int temperatures = s.learner->log_alpha().size();
  const bool v_net = s.learner->config().variant == algo::Variant::kValueNetwork;
  s.metrics = std::make_unique<MetricsFile>((s.dir() / "metrics.csv").string(), names,
                                            temperatures, v_net);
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
  std::ofstream(s.dir() / "bsn.toml") << s.bsn.ToToml();
  Build(s);
  OpenOutputs(s);
  s.keeper = std::make_unique<CheckpointKeeper>((s.dir() / "checkpoints").string(), c.keep_checkpoints);
  s.pool->Reset();
  std::copy(s.pool->obs().begin(), s.pool->obs().end(), s.obs.begin());
  s.progress->Message(fmt::format("bsac: training {} on {} with BSN '{}' ({} nodes), {} steps, seed {}, "
                                  "{} env(s), {} thread(s), critic variant {} (reward scale {:g}, "
                                  "temperature {}); run folder {}",
                                  s.bsn.num_nodes() == 1 ? "SAC" : "BSAC", c.env, s.bsn.name(), s.bsn.num_nodes(), c.steps, c.seed, c.envs,
                                  c.ResolvedThreads(), c.variant, c.reward_scale,
                                  c.auto_alpha ? "tuned" : fmt::format("fixed at {:g}", c.initial_alpha), c.out));
  return Loop();
}

int Trainer::Loop() {
  State& s = *s_;
  const RunConfig& c = s.config;
  const int e_count = c.envs, a = s.spec.action_size;
  InstallStopSignals();
  const double start = Now();
  double rate_time = start;
  int64_t rate_steps = s.step, rate_updates = s.updates;
  double env_rate = 0, update_rate = 0;
  const int64_t learning_starts = std::max<int64_t>(c.random_steps, c.batch);
  std::vector<uint8_t> terminated(e_count);
  // A metrics row with the counters, the last update's statistics and the rates filled in.
  auto metrics_row = [&](const char* kind) {
    MetricsRow row;
    row.kind = kind;
    row.step = s.step;
    row.wall_seconds = s.wall_offset + Now() - start;
    row.episode = s.episodes;
    row.critic_loss = s.last_stats.critic_loss;
    row.actor_loss = s.last_stats.actor_loss;
    row.alpha_loss = s.last_stats.alpha_loss;
    row.value_loss = s.last_stats.value_loss;
    row.mean_q = s.last_stats.mean_q;
    row.alpha = s.last_stats.alpha;
    row.entropy = s.last_stats.entropy;
    row.updates_per_second = update_rate;
    row.env_steps_per_second = env_rate;
    return row;
  };
  auto progress_state = [&] {
    return ProgressState{s.step, c.steps, env_rate, update_rate, s.last_train_return,
                         s.last_eval_return, s.wall_offset + Now() - start};
  };

  while (s.step < c.steps) {
    const bool learning = s.step >= learning_starts;
    const double iteration_start = learning ? Now() : 0.0;
    const int64_t updates_before = s.updates;
    // Act.
    if (s.step < c.random_steps) {
      kernels::FillUniform(s.action.data(), int64_t{e_count} * a, -1.0f, 1.0f, c.seed,
                           kRandomActionStream, static_cast<uint64_t>(s.step) * a);
    } else {
      s.learner->Act(s.obs.data(), e_count, false, kPolicyStreamBase + s.step, s.action.data());
    }
    for (size_t i = 0; i < s.action.size(); ++i) {
      s.env_action[i] = s.center[i % a] + s.half[i % a] * s.action[i];
    }
    s.pool->Step(s.env_action);
    for (int e = 0; e < e_count; ++e) {
      terminated[e] = s.pool->terminated()[e] || (c.truncation_as_termination && s.pool->truncated()[e]);
    }
    s.replay->Add(s.obs.data(), s.action.data(), s.pool->reward().data(), terminated.data(),
                  s.pool->truncated().data(), s.pool->final_obs().data());
    std::copy(s.pool->obs().begin(), s.pool->obs().end(), s.obs.begin());
    s.step += e_count;

    // Learn: updates_per_step updates per env step once learning has started.
    if (s.step >= learning_starts && s.replay->size() >= c.batch) {
      const int64_t target = static_cast<int64_t>(std::floor((s.step - learning_starts + e_count) * c.updates_per_step));
      while (s.updates < target) {
        s.replay->Sample(c.batch, c.seed, static_cast<uint64_t>(s.updates), s.batch);
        s.last_stats = s.learner->Update(s.batch, static_cast<uint64_t>(s.updates));
        ++s.updates;
        const algo::UpdateStats& st = s.last_stats;
        if (!std::isfinite(st.critic_loss) || !std::isfinite(st.actor_loss) ||
            !std::isfinite(st.value_loss)) {
          const bool critic = !std::isfinite(st.critic_loss), value = !std::isfinite(st.value_loss);
          const char* which = critic ? "critic" : value ? "value" : "actor";
          s.progress->Finish();
          s.progress->Message(fmt::format(
              "bsac: training diverged at step {} (update {}): the {} loss is {}. Stopped without "
              "writing a checkpoint; the last good one is {}. Try a smaller learning rate "
              "(--{}-lr) or gradient clipping (--max-grad-norm).",
              s.step, s.updates, which,
              critic ? st.critic_loss : value ? st.value_loss : st.actor_loss,
              LatestCheckpointName(s.dir()), value ? "critic" : which), 0);
          return kExitDiverged;
        }
      }
    }

    if (learning) {
      s.throughput.seconds += Now() - iteration_start;
      s.throughput.env_steps += e_count;
      s.throughput.updates += s.updates - updates_before;
    }

    // Finished training episodes.
    for (int e = 0; e < e_count; ++e) {
      if (!s.pool->terminated()[e] && !s.pool->truncated()[e]) continue;
      ++s.episodes;
      s.last_train_return = s.pool->episode_return()[e];
      MetricsRow row = metrics_row("train");
      row.value = s.last_train_return;
      row.length = s.pool->episode_length()[e];
      s.metrics->Write(row);
    }

    // Rates over the last second or so.
    const double now = Now();
    if (now - rate_time >= 1.0) {
      env_rate = (s.step - rate_steps) / (now - rate_time);
      update_rate = (s.updates - rate_updates) / (now - rate_time);
      rate_time = now;
      rate_steps = s.step;
      rate_updates = s.updates;
    }

    // Evaluate, draw, checkpoint.
    const bool last = s.step >= c.steps;
    if (s.step / c.eval_every > s.evals || last) {
      if (s.step / c.eval_every > s.evals) s.evals = s.step / c.eval_every;
      const bool actor_ok = AllFinite(s.learner->actor_params());
      const bool critic_ok = AllFinite(s.learner->critic_params());
      if (!actor_ok || !critic_ok || !AllFinite(s.learner->value_params())) {
        s.progress->Finish();
        s.progress->Message(fmt::format(
            "bsac: training diverged at step {}: the {} parameters hold NaN or infinity. Stopped "
            "without writing a checkpoint; the last good one is {}.",
            s.step, !actor_ok ? "actor" : !critic_ok ? "critic" : "value",
            LatestCheckpointName(s.dir())), 0);
        return kExitDiverged;
      }
      const EvalResult r = Evaluate(c.eval_episodes, static_cast<uint64_t>(s.evals));
      if (c.eval_episodes > 0) {
        s.last_eval_return = r.mean;
        MetricsRow row = metrics_row("eval");
        row.value = r.mean;
        row.length = r.mean_length;
        row.eval_std = r.std;
        row.eval_min = r.min;
        row.eval_max = r.max;
        s.metrics->Write(row);
        s.progress->Message(fmt::format("eval at step {}: return {:.1f} +- {:.1f} (min {:.1f}, max {:.1f}) "
                                        "over {} episodes, length {:.0f}",
                                        s.step, r.mean, r.std, r.min, r.max, c.eval_episodes, r.mean_length),
                            2);
      }
      Checkpoint(Now() - start);
      try {
        PlotRun(s.dir().string(), fmt::format("{} {} seed {}", c.env, s.bsn.name(), c.seed),
                (s.dir() / "learning_curve.png").string());
      } catch (const std::exception& e) {
        s.progress->Message(fmt::format("bsac: warning: {}", e.what()), 1);
      }
    }

    s.progress->Update(progress_state());
    if (StopRequested() && !last) {
      Checkpoint(Now() - start);
      s.progress->Finish();
      s.progress->Message(fmt::format("bsac: stopped by signal {} at step {}; checkpoint written. "
                                      "Continue with: bsac resume {}",
                                      StopSignal(), s.step, c.out), 0);
      return kExitDone;
    }
  }
  s.progress->Update(progress_state(), true);
  s.progress->Finish();
  s.progress->Message(fmt::format("bsac: done, {} env steps, {} updates, last evaluation {}. Results in "
                                  "{}: metrics.csv, learning_curve.png, checkpoints/",
                                  s.step, s.updates,
                                  std::isfinite(s.last_eval_return) ? fmt::format("{:.1f}", s.last_eval_return) : "-",
                                  c.out),
                      0);
  return kExitDone;
}

}  // namespace bsac::engine

namespace bsac::engine {
namespace {

// The trainer's own state inside a checkpoint (CheckpointInfo::trainer_state): counters, the
// current observations, the last update's statistics and every env's snapshot.
class Bytes {
 public:
  template <typename T>
  void Put(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void PutString(const std::string& s) {
    Put(static_cast<uint64_t>(s.size()));
    out_ += s;
  }
  template <typename T>
  void PutVector(const std::vector<T>& v) {
    Put(static_cast<uint64_t>(v.size()));
    out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  std::string str() const { return out_; }

 private:
  std::string out_;
};

class BytesReader {
 public:
  explicit BytesReader(const std::string& in) : in_(in) {}
  template <typename T>
  T Get() {
    Need(sizeof(T));
    T v;
    std::memcpy(&v, in_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  std::string GetString() {
    const auto n = Get<uint64_t>();
    Need(n);
    std::string s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  template <typename T>
  std::vector<T> GetVector() {
    const auto n = Get<uint64_t>();
    Need(n * sizeof(T));
    std::vector<T> v(n);
    std::memcpy(v.data(), in_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return v;
  }
  bool done() const { return pos_ == in_.size(); }

 private:
  void Need(uint64_t n) const {
    if (pos_ + n > in_.size()) throw std::runtime_error("checkpoint: the trainer state is truncated");
  }
  const std::string& in_;
  size_t pos_ = 0;
};

// 2: value_loss appended (the V-network variant); 1 is read as value_loss 0.
constexpr uint32_t kTrainerStateVersion = 2;

}  // namespace

void Trainer::Checkpoint(double session_seconds) {
  State& s = *s_;
  const RunConfig& c = s.config;
  Bytes b;
  b.Put(kTrainerStateVersion);
  b.Put(s.step);
  b.Put(s.episodes);
  b.Put(s.updates);
  b.Put(s.evals);
  b.Put(s.wall_offset + session_seconds);
  b.Put(s.last_train_return);
  b.Put(s.last_eval_return);
  b.Put(s.last_stats.critic_loss);
  b.Put(s.last_stats.actor_loss);
  b.Put(s.last_stats.alpha_loss);
  b.Put(s.last_stats.mean_q);
  b.PutVector(s.last_stats.alpha);
  b.PutVector(s.last_stats.entropy);
  b.PutVector(s.obs);
  b.Put(static_cast<int32_t>(c.envs));
  for (int e = 0; e < c.envs; ++e) b.PutString(s.pool->env(e).Snapshot());
  b.Put(s.last_stats.value_loss);  // since version 2

  CheckpointInfo info;
  info.task_id = c.env;
  info.action_low = s.spec.action_low;
  info.action_high = s.spec.action_high;
  info.config_toml = ToToml(c);
  info.step = s.step;
  info.episode = s.episodes;
  info.eval_return = s.last_eval_return;
  info.trainer_state = b.str();
  info.mujoco_version = vecenv::FormatMujocoVersion(vecenv::CurrentMujocoVersion().library);
  // The replay dump first: a checkpoint on disk always has a dump of its step beside it (or a
  // newer one, which resume detects and declines).
  if (c.save_replay) SaveReplayDump((s.dir() / "checkpoints" / "replay.h5").string(), *s.replay);
  const std::string path = s.keeper->Save(*s.learner, info);
  s.progress->Message("checkpoint " + path, 2);
}

int Trainer::Resume(const std::string& run_dir, std::FILE* log, int threads_override) {
  const fs::path dir(run_dir);
  const fs::path config_path = dir / "config.toml";
  if (!fs::exists(config_path)) {
    throw std::invalid_argument(run_dir + " is not a run folder (no config.toml)");
  }
  RunConfig config;
  ApplyToml(ReadFile(config_path.string()), config_path.string(), config);
  config.out = run_dir;
  if (threads_override > 0) config.threads = threads_override;
  const auto latest = CheckpointKeeper::Latest((dir / "checkpoints").string());
  if (!latest) throw std::invalid_argument("run " + run_dir + " has no checkpoint to resume from");

  Trainer t(config, log, ReadCheckpointInfo(*latest).bsn_toml);
  State& s = *t.s_;
  Build(s);
  CheckpointInfo info;
  LoadCheckpoint(*latest, *s.learner, &info, config.env);
  BytesReader r(info.trainer_state);
  const uint32_t state_version = r.Get<uint32_t>();
  if (state_version != 1 && state_version != kTrainerStateVersion) {
    throw std::runtime_error(*latest + ": trainer state of version " +
                             std::to_string(state_version) + ", this engine reads 1 and " +
                             std::to_string(kTrainerStateVersion) + " (a newer engine wrote it?)");
  }
  s.step = r.Get<int64_t>();
  s.episodes = r.Get<int64_t>();
  s.updates = r.Get<int64_t>();
  s.evals = r.Get<int64_t>();
  s.wall_offset = r.Get<double>();
  s.last_train_return = r.Get<double>();
  s.last_eval_return = r.Get<double>();
  s.last_stats.critic_loss = r.Get<double>();
  s.last_stats.actor_loss = r.Get<double>();
  s.last_stats.alpha_loss = r.Get<double>();
  s.last_stats.mean_q = r.Get<double>();
  s.last_stats.alpha = r.GetVector<double>();
  s.last_stats.entropy = r.GetVector<double>();
  const auto obs = r.GetVector<float>();
  if (obs.size() != s.obs.size() || r.Get<int32_t>() != config.envs) {
    throw std::runtime_error(*latest + ": trainer state does not match the run's env count");
  }
  s.obs = obs;
  s.pool->Reset();
  for (int e = 0; e < config.envs; ++e) s.pool->env(e).Restore(r.GetString());
  if (state_version >= 2) s.last_stats.value_loss = r.Get<double>();
  if (!r.done()) throw std::runtime_error(*latest + ": trailing bytes in the trainer state");

  const fs::path dump = dir / "checkpoints" / "replay.h5";
  bool exact = false;
  if (fs::exists(dump)) {
    algo::ReplayBuffer replay = LoadReplayDump(dump.string());
    if (replay.added() == s.step && replay.capacity() == s.replay->capacity()) {
      *s.replay = std::move(replay);
      exact = true;
    }
  }
  OpenOutputs(s);
  s.keeper = std::make_unique<CheckpointKeeper>((dir / "checkpoints").string(), config.keep_checkpoints);
  s.progress->Message(fmt::format(
      "bsac: resuming {} from {} at step {} of {}{}", run_dir, *latest, s.step, config.steps,
      exact ? " (with its replay dump: the run continues exactly)"
            : " (without a matching replay dump: the replay starts empty, so the run will differ "
              "from an uninterrupted one)"));
  return t.Loop();
}

// The run configuration and BSN of a checkpoint, retargeted to `task` (when given).
static RunConfig CheckpointConfig(const std::string& checkpoint, const CheckpointInfo& info,
                                  const std::string& task, uint64_t seed, int threads) {
  RunConfig config;
  ApplyToml(info.config_toml, checkpoint + ":/config", config);
  if (!task.empty()) config.env = task;
  config.threads = threads;
  config.seed = seed;
  return config;
}

std::unique_ptr<algo::BsacLearner> LoadPolicy(const std::string& checkpoint, const std::string& task,
                                              uint64_t seed, int threads) {
  const CheckpointInfo info = ReadCheckpointInfo(checkpoint);
  const RunConfig config = CheckpointConfig(checkpoint, info, task, seed, threads);
  Trainer t(config, stdout, info.bsn_toml);
  const Trainer::State& s = *t.s_;
  auto learner = std::make_unique<algo::BsacLearner>(s.bsn, s.spec.obs_size, s.half,
                                                     config.LearnerConfig(), config.ResolvedThreads());
  LoadCheckpoint(checkpoint, *learner, nullptr, task.empty() ? info.task_id : "");
  return learner;
}

EvalResult EvaluateCheckpoint(const std::string& checkpoint, int episodes, const std::string& task,
                              uint64_t seed, int threads) {
  const CheckpointInfo info = ReadCheckpointInfo(checkpoint);
  Trainer t(CheckpointConfig(checkpoint, info, task, seed, threads), stdout, info.bsn_toml);
  t.s_->learner = LoadPolicy(checkpoint, task, seed, threads);
  return t.Evaluate(episodes, 0);
}

}  // namespace bsac::engine
