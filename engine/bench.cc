#include "engine/bench.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <vector>

#include "perf/pool_probe.h"
#include "perf/update_probe.h"
#include "engine/provenance.h"
#include "engine/trainer.h"
#include "engine/version.h"
#include "kernels/fma_peak.h"
#include "kernels/gemm.h"
#include "kernels/isa.h"
#include "vecenv/mujoco_version.h"
#include "vecenv/registry.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

// One measured row: where it was measured and its figures, in the order printed.
struct Row {
  std::string section, task, preset;
  int envs = 0, threads = 0, batch = 0;
  std::vector<std::pair<std::string, double>> metrics;
};

std::string EnvOrUnset(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr ? v : "unset";
}

ordered_json Machine() {
  return {{"cpu", CpuModel()},
          {"cores", std::thread::hardware_concurrency()},
          {"OPENBLAS_CORETYPE", EnvOrUnset("OPENBLAS_CORETYPE")},
          {"OPENBLAS_L2_SIZE", EnvOrUnset("OPENBLAS_L2_SIZE")}};
}

ordered_json Build() {
  return {{"engine", kEngineVersion},
          {"commit", GitCommit()},
          {"build_type", kBuildType},
          {"compiler", kCompiler},
          {"isa", kernels::IsaName(kernels::ActiveIsa())},
          {"fma", kernels::FmaVectorName()},
          {"blas_core", kernels::BlasCoreName()},
          {"mujoco", vecenv::FormatMujocoVersion(vecenv::CurrentMujocoVersion().library)}};
}

std::string BuildLabel(const ordered_json& b) {
  return fmt::format("bsac {} {} {}, {} kernels ({} FMA), OpenBLAS {} kernels, MuJoCo {}",
                     b["engine"].get<std::string>(), b["build_type"].get<std::string>(),
                     b["compiler"].get<std::string>(), b["isa"].get<std::string>(),
                     b["fma"].get<std::string>(),
                     b["blas_core"].get<std::string>(), b["mujoco"].get<std::string>());
}

class Bench {
 public:
  Bench(const BenchOptions& o, std::ostream& out) : o_(o), out_(out) {
    threads_ = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
    seconds_ = o.seconds > 0 ? o.seconds : (o.quick ? 0.25 : 1.0);
    e2e_steps_ = o.e2e_steps > 0 ? o.e2e_steps : (o.quick ? 400 : 3000);
  }

  void Run() {
    const std::vector<int> thread_counts =
        threads_ == 1 ? std::vector<int>{1} : std::vector<int>{1, threads_};
    Peak(thread_counts);
    Pool();
    Updates(thread_counts);
    Actor(thread_counts);
    EndToEnd();
    PpoEndToEnd();
  }

  void Write(const std::string& json_path, const std::string& csv_path) const {
    const ordered_json machine = Machine(), build = Build();
    ordered_json doc = {{"format", "bsac-bench v1"},
                        {"mode", o_.quick ? "quick" : "full"},
                        {"seconds_per_row", seconds_},
                        {"machine", machine},
                        {"build", build},
                        {"results", ordered_json::array()}};
    for (const Row& r : rows_) {
      ordered_json j = {{"section", r.section}};
      if (!r.task.empty()) j["task"] = r.task;
      if (!r.preset.empty()) j["preset"] = r.preset;
      if (r.envs > 0) j["envs"] = r.envs;
      j["threads"] = r.threads;
      if (r.batch > 0) j["batch"] = r.batch;
      for (const auto& [name, value] : r.metrics) j[name] = value;
      doc["results"].push_back(j);
    }
    WriteFile(json_path, doc.dump(2) + "\n");
    // CSV: one line per figure, each labelled with the machine and the build.
    std::string csv = "section,task,preset,envs,threads,batch,metric,value,cpu,cores,build\n";
    const std::string cpu = Quote(machine["cpu"].get<std::string>());
    const std::string label = Quote(BuildLabel(build));
    for (const Row& r : rows_) {
      for (const auto& [name, value] : r.metrics) {
        csv += fmt::format("{},{},{},{},{},{},{},{:.6g},{},{},{}\n", r.section, r.task, r.preset,
                           r.envs > 0 ? std::to_string(r.envs) : "", r.threads,
                           r.batch > 0 ? std::to_string(r.batch) : "", name, value, cpu,
                           machine["cores"].get<unsigned>(), label);
      }
    }
    WriteFile(csv_path, csv);
  }

 private:
  static std::string Quote(const std::string& s) {
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  }

  static void WriteFile(const std::string& path, const std::string& text) {
    const std::string tmp = path + ".tmp";
    {
      std::ofstream f(tmp, std::ios::trunc);
      f << text;
      f.flush();
      if (!f) {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw std::runtime_error("cannot write " + path);
      }
    }
    fs::rename(tmp, path);
  }

  void Peak(const std::vector<int>& thread_counts) {
    out_ << "FMA peak (register-only FMA loop at full vector width, per thread CPU time)\n";
    for (int t : thread_counts) {
      const double gflops = kernels::MeasureFmaPeakGflops(t);
      peak_[t] = gflops;
      rows_.push_back({"fma_peak", "", "", 0, t, 0, {{"GFLOPS", gflops}}});
      out_ << fmt::format("  {} thread{:<2} {:>8.1f} GFLOP/s\n", t, t == 1 ? "" : "s", gflops);
    }
  }

  void Pool() {
    out_ << "\nPool env steps/s against the raw MuJoCo loop (same steps replayed side by side)\n";
    out_ << fmt::format("  {:<14} {:>5} {:>7} {:>11} {:>11} {:>9}\n", "task", "envs", "threads",
                        "pool/s", "raw/s", "pool/raw");
    const std::vector<std::string> tasks =
        o_.quick ? std::vector<std::string>{"Hopper-v2"}
                 : std::vector<std::string>{"Hopper-v2", "Walker2d-v2", "Humanoid-v2"};
    for (const auto& task : tasks) {
      for (auto [e, t] : {std::pair{1, 1}, std::pair{16, threads_}}) {
        perf::PoolProbe probe(task, e, t);
        std::string error = probe.Check();
        if (error.empty()) probe.RunFor(seconds_);
        const perf::PoolRates r = error.empty() ? probe.Rates(&error) : perf::PoolRates{};
        if (!error.empty()) throw std::runtime_error("pool " + task + ": " + error);
        rows_.push_back({"pool", task, "", e, t, 0,
                         {{"env_steps_per_s", r.pool_steps_per_s},
                          {"raw_env_steps_per_s", r.raw_steps_per_s},
                          {"raw_ratio", r.raw_ratio}}});
        out_ << fmt::format("  {:<14} {:>5} {:>7} {:>11.0f} {:>11.0f} {:>9.2f}\n", task, e, t,
                            r.pool_steps_per_s, r.raw_steps_per_s, r.raw_ratio);
      }
    }
  }

  struct Net {
    std::string preset, task;
  };
  std::vector<Net> Nets() const {
    if (o_.quick) return {{"sac", "Hopper-v2"}, {"hopper-3p", "Hopper-v2"}};
    return {{"sac", "Hopper-v2"},       {"hopper-3p", "Hopper-v2"},   {"sac", "Walker2d-v2"},
            {"walker2d-5p", "Walker2d-v2"}, {"sac", "Humanoid-v2"},   {"humanoid-3p", "Humanoid-v2"},
            {"humanoid-5p", "Humanoid-v2"}, {"humanoid-9p", "Humanoid-v2"}};
  }
  // The update rows: every net under BSAC, and TD3 and DDPG on each task's one-node actor.
  struct UpdateRow {
    Net net;
    std::string algo;  // "target-q" (BSAC/SAC), "td3", "ddpg"
  };
  std::vector<UpdateRow> UpdateRows() const {
    std::vector<UpdateRow> rows;
    for (const Net& n : Nets()) rows.push_back({n, "target-q"});
    for (const char* task : {"Hopper-v2", "Walker2d-v2", "Humanoid-v2"}) {
      if (o_.quick && std::string(task) != "Hopper-v2") continue;
      rows.push_back({{"sac", task}, "td3"});
      rows.push_back({{"sac", task}, "ddpg"});
    }
    return rows;
  }

  void Updates(const std::vector<int>& thread_counts) {
    const int batch = 256;
    out_ << fmt::format("\nUpdates (batch {}, 2 x 256 networks; GFLOP/s of the declared flops)\n", batch);
    out_ << fmt::format("  {:<12} {:<12} {:>7} {:>10} {:>9} {:>8}\n", "preset", "task", "threads",
                        "updates/s", "GFLOP/s", "of peak");
    for (const UpdateRow& row : UpdateRows()) {
      const Net& n = row.net;
      const std::string label = row.algo == "target-q" ? n.preset : row.algo;
      const vecenv::TaskSpec spec = vecenv::GetTaskSpec(n.task);
      for (int t : thread_counts) {
        perf::UpdateProbe probe(n.preset, spec.obs_size, spec.action_size, batch, t, row.algo);
        if (const std::string error = probe.Check(); !error.empty()) {
          throw std::runtime_error("update " + label + ": " + error);
        }
        const double rate = probe.UpdatesPerSecond(seconds_);
        const double gflops = rate * probe.FlopsPerUpdate() * 1e-9;
        rows_.push_back({"update", n.task, label, 0, t, batch,
                         {{"updates_per_s", rate},
                          {"flops_per_update", probe.FlopsPerUpdate()},
                          {"GFLOPS", gflops},
                          {"peak_frac", gflops / peak_.at(t)}}});
        out_ << fmt::format("  {:<12} {:<12} {:>7} {:>10.1f} {:>9.1f} {:>8.2f}\n", label,
                            n.task, t, rate, gflops, gflops / peak_.at(t));
      }
    }
  }

  void Actor(const std::vector<int>& thread_counts) {
    out_ << "\nActor at batch 1 (deterministic action for one env, median), against reading its "
            "weights once on one thread\n";
    out_ << fmt::format("  {:<12} {:<12} {:>7} {:>10} {:>9} {:>10} {:>9} {:>7}\n", "preset",
                        "task", "threads", "us/action", "weight KB", "floor us", "of floor",
                        "paired");
    for (const Net& n : Nets()) {
      for (int t : thread_counts) {
        perf::ActProbe probe(n.preset, n.task, t);
        const double us = probe.Microseconds(seconds_ / 2);
        const double floor = probe.WeightStreamMicroseconds(seconds_ / 4);
        // The same ratio from interleaved pairs (ActProbe::FloorRatio), which the machine's
        // drift between the two medians above leaves.
        const double paired = probe.FloorRatio(seconds_ / 4);
        rows_.push_back({"act", n.task, n.preset, 0, t, 1,
                         {{"microseconds", us},
                          {"weight_bytes", static_cast<double>(probe.weight_bytes())},
                          {"weight_stream_microseconds", floor},
                          {"floor_ratio", us / floor},
                          {"paired_floor_ratio", paired}}});
        out_ << fmt::format(
            "  {:<12} {:<12} {:>7} {:>10.1f} {:>9.0f} {:>10.1f} {:>9.2f} {:>7.2f}\n", n.preset,
            n.task, t, us, probe.weight_bytes() / 1024.0, floor, us / floor, paired);
      }
    }
  }

  void EndToEnd() {
    RunConfig c;
    c.env = "Hopper-v2";
    c.Set("bsn", std::string("hopper-3p"));
    const int64_t batch = std::get<int64_t>(c.Get("batch"));
    c.Set("random_steps", batch);
    c.steps = batch + e2e_steps_;
    c.threads = threads_;
    // The update alone right before and right after the run: on a shared machine the rate
    // drifts over the run's tens of seconds, so the bracket, not a row measured minutes
    // earlier, is what the run compares with.
    const auto update_only = [&] {
      const vecenv::TaskSpec spec = vecenv::GetTaskSpec(c.env);
      perf::UpdateProbe probe("hopper-3p", spec.obs_size, spec.action_size,
                              static_cast<int>(batch), threads_);
      if (const std::string error = probe.Check(); !error.empty()) {
        throw std::runtime_error("update hopper-3p: " + error);
      }
      return probe.UpdatesPerSecond(seconds_);
    };
    const double before = update_only();
    const Trainer::Throughput tp = TrainBriefly(c);
    const double after = update_only();
    const double steps_rate = tp.env_steps / tp.seconds, update_rate = tp.updates / tp.seconds;
    const double alone = (before + after) / 2;
    const double other_share = 1 - tp.learn_seconds / tp.seconds;
    rows_.push_back({"train", c.env, "hopper-3p", c.envs, threads_, static_cast<int>(batch),
                     {{"env_steps_per_s", steps_rate},
                      {"updates_per_s", update_rate},
                      {"env_steps", static_cast<double>(tp.env_steps)},
                      {"updates", static_cast<double>(tp.updates)},
                      {"seconds", tp.seconds},
                      {"update_only_before_per_s", before},
                      {"update_only_after_per_s", after},
                      {"of_update_only", update_rate / alone},
                      {"act_step_store_share", other_share}}});
    out_ << fmt::format("\nEnd-to-end training ({} with {}, 1 env, {} thread(s), {} learning steps; "
                        "act + step + store + update)\n", c.env, "hopper-3p", threads_, tp.env_steps);
    out_ << fmt::format("  {:.1f} env steps/s, {:.1f} updates/s; the update alone {:.1f} before "
                        "and {:.1f} after: {:.2f} of it\n",
                        steps_rate, update_rate, before, after, update_rate / alone);
    out_ << fmt::format("  acting, stepping and storing: {:.1f}% of the learning loop's time\n",
                        100 * other_share);
  }

  // The trainer's throughput over a short run in a temporary folder (no evaluation; the one
  // checkpoint, at the last step, is outside the measured time).
  static Trainer::Throughput TrainBriefly(RunConfig c) {
    c.eval_every = c.steps + 1;
    c.eval_episodes = 0;
    c.save_replay = false;
    c.keep_checkpoints = 1;
    c.verbosity = 0;
    const fs::path dir = fs::temp_directory_path() / fmt::format("bsac-bench-{}", getpid());
    std::error_code ec;
    fs::remove_all(dir, ec);
    c.out = dir.string();
    std::FILE* null = std::fopen("/dev/null", "w");
    Trainer::Throughput tp;
    try {
      Trainer trainer(c, null != nullptr ? null : stderr);
      const int code = trainer.Run();
      if (code != kExitDone) {
        throw std::runtime_error(fmt::format("the training run stopped with exit code {}", code));
      }
      tp = trainer.throughput();
    } catch (...) {
      if (null != nullptr) std::fclose(null);
      fs::remove_all(dir, ec);
      throw;
    }
    if (null != nullptr) std::fclose(null);
    fs::remove_all(dir, ec);
    return tp;
  }

  // PPO end to end (rollouts and updates) against the raw MuJoCo loop of the same task on the
  // same threads, each measured in this run.
  void PpoEndToEnd() {
    const std::vector<std::string> tasks =
        o_.quick ? std::vector<std::string>{"Hopper-v2"}
                 : std::vector<std::string>{"Hopper-v2", "Humanoid-v2"};
    const int iterations = o_.quick ? 2 : 4;
    out_ << fmt::format("\nPPO end to end ({} threads, {} iterations of 2048 steps: rollout + "
                        "update) against the raw MuJoCo loop on {} threads\n",
                        threads_, iterations, threads_);
    out_ << fmt::format("  {:<12} {:>5} {:>12} {:>11} {:>9}\n", "task", "envs", "env steps/s",
                        "raw/s", "ppo/raw");
    for (const auto& task : tasks) {
      perf::PoolProbe raw(task, 32, threads_);
      std::string error = raw.Check();
      if (error.empty()) raw.RunFor(seconds_);
      const perf::PoolRates r = error.empty() ? raw.Rates(&error) : perf::PoolRates{};
      if (!error.empty()) throw std::runtime_error("pool " + task + ": " + error);
      for (int e : {1, 8, 32}) {
        RunConfig c("ppo");
        c.env = task;
        c.envs = e;
        c.threads = threads_;
        c.steps = int64_t{iterations} * 2048;
        const Trainer::Throughput tp = TrainBriefly(c);
        const double rate = tp.env_steps / tp.seconds;
        rows_.push_back({"ppo_train", task, "ppo", e, threads_, 0,
                         {{"env_steps_per_s", rate},
                          {"raw_env_steps_per_s", r.raw_steps_per_s},
                          {"raw_ratio", rate / r.raw_steps_per_s},
                          {"updates", static_cast<double>(tp.updates)},
                          {"seconds", tp.seconds}}});
        out_ << fmt::format("  {:<12} {:>5} {:>12.0f} {:>11.0f} {:>9.2f}\n", task, e, rate,
                            r.raw_steps_per_s, rate / r.raw_steps_per_s);
      }
    }
  }

  const BenchOptions& o_;
  std::ostream& out_;
  int threads_ = 1;
  double seconds_ = 1;
  int64_t e2e_steps_ = 0;
  std::map<int, double> peak_;
  std::vector<Row> rows_;
};

}  // namespace

int RunBench(const BenchOptions& options, std::ostream& out, std::ostream& err) {
  // Check that both outputs can be written before measuring for minutes.
  for (const std::string& path : {options.json, options.csv}) {
    const fs::path parent = fs::absolute(path).parent_path();
    if (!fs::is_directory(parent) || access(parent.c_str(), W_OK) != 0) {
      err << "bsac bench: cannot write " << path << " (folder " << parent.string()
          << " missing or not writable); choose another --json / --csv\n";
      return 2;
    }
  }
  const ordered_json machine = Machine();
  out << fmt::format("bsac bench ({}): {}, {} cores; {}\n", options.quick ? "quick" : "full",
                     machine["cpu"].get<std::string>(), machine["cores"].get<unsigned>(),
                     BuildLabel(Build()));
  if (machine["OPENBLAS_CORETYPE"] != "unset" || machine["OPENBLAS_L2_SIZE"] != "unset") {
    out << "note: OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE are set and choose OpenBLAS's kernels; "
           "unset them (env -u ...) to measure what the machine can do\n";
  }
  out << "\n";
  try {
    Bench bench(options, out);
    bench.Run();
    bench.Write(options.json, options.csv);
  } catch (const std::exception& e) {
    err << "bsac bench: " << e.what() << "\n";
    return 1;
  }
  out << fmt::format("\nFigures written to {} and {}\n", options.json, options.csv);
  return 0;
}

}  // namespace bsac::engine
