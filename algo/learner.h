// The learner interface: what the engine needs of an algorithm, and nothing of how it learns.
//
// Data flow of one trainer iteration through it (E envs):
//   obs[E x O] -> Explore (warm-up or policy actions, tanh space) -> env -> Observe (store the
//   transitions) -> Learn (the updates due by now) -> metrics row (MetricColumns / Metrics);
//   every evaluation: Act(deterministic) on fresh envs; every checkpoint: Networks() rows and
//   the replay (when the learner keeps one) are written and read back by engine/checkpoint.
// Every network is a row {name, parameters, optimiser state, target} with readable named
// tensors, so that checkpoints are written and checked by one table-driven loop.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "algo/settings.h"
#include "algo/streams.h"
#include "kernels/adam.h"

namespace bsac::algo {

class ReplayBuffer;

// One readable tensor gathered from runs of a network's flat parameter array.
struct TensorPiece {
  int64_t src = 0, dst = 0, count = 0;  // floats: flat offset, tensor offset, run length
};
struct NamedTensor {
  std::string path;                      // relative to the network's group: "hip/layer0/weight"
  std::vector<int64_t> shape;
  std::vector<TensorPiece> pieces;
};

// An attribute that describes a group for readers without our code. group is relative to the
// file's root ("actor/hip/layer0").
using AttributeValue = std::variant<int64_t, double, std::string, std::vector<int64_t>,
                                    std::vector<std::string>>;
struct FileAttribute {
  std::string group, name;
  AttributeValue value;
};

struct NetworkRow {
  std::string name;                      // its group: "actor", "critic", "temperature"
  // Flat, `size` floats (padding included). Taken through the arena's non-const access, which
  // marks its values as changed (kernels::ParamArena::generation): a writer takes the rows
  // again right before it writes, not long before.
  float* params = nullptr;
  int64_t size = 0;
  std::vector<NamedTensor> tensors;      // together they cover every non-padding float once
  int64_t covered = 0;                   // floats of real parameters in `params`
  // Optimiser state: Adam's moments stored in the tensors' layout under
  // optimizer/<optimizer_name>/{m,v}/<path>, its step count at optimizer/<optimizer_name>/step.
  // flat_moments (one tensor): optimizer/<optimizer_name>/{m,v} hold that tensor's moments.
  kernels::Adam* optimizer = nullptr;
  std::string optimizer_name;            // empty: `name`
  bool flat_moments = false;
  // Target network (same layout), stored under target_name; null: none.
  float* target = nullptr;
  std::string target_name;
  // Descriptions of the group (and, with on_target, the target's group); paths relative to the
  // row's group, "" for the group itself.
  std::vector<FileAttribute> attributes;
  std::vector<FileAttribute> target_attributes;
};

// A column of metrics.csv from the learner; guard: the run stops (diverged) when it is not
// finite after an update.
struct MetricColumn {
  std::string name;
  bool guard = false;
};

// What a learner is made for.
struct LearnerContext {
  int obs_size = 0, action_size = 0;
  std::vector<float> action_scale;       // [A] half ranges of the task's action bounds
  int num_envs = 1;                      // transitions per Observe
  int threads = 1;
  uint64_t seed = 0;
  // The structure a checkpoint carries (/bsn@toml), used instead of the settings' preset name or
  // spec file so that loading never depends on a file that may have moved; empty: from settings.
  std::string structure_toml;
  int64_t total_steps = 0;               // the run's env steps (learning-rate schedules); 0: none
};

// E transitions of one env step, batch-major: obs and action [E x O], [E x A] (tanh space),
// next_obs is final_obs for envs whose episode ended (terminated or truncated).
struct Transitions {
  const float* obs = nullptr;
  const float* action = nullptr;
  const double* reward = nullptr;
  const uint8_t* terminated = nullptr;   // no bootstrap (truncation counted in when configured)
  const uint8_t* truncated = nullptr;
  const float* final_obs = nullptr;      // [E x O]: the last observation of ended episodes
  const float* next_obs = nullptr;       // [E x O]: what the envs return (a new episode's first
                                         // observation where one ended)
};

// Learner state other than networks that a checkpoint carries, for exact resume and for using
// the policy (PPO's normalisation statistics, a partly collected rollout): an array written at
// `path` (relative to the file's root) and read back exactly. One of the three pointers is set,
// to product(shape) elements.
struct StateArray {
  std::string path;                      // "obs_normalizer/mean"
  std::vector<int64_t> shape;
  double* f64 = nullptr;
  float* f32 = nullptr;
  int64_t* i64 = nullptr;
  // Checks values read from a file (as doubles, which hold every float and counter exactly)
  // before anything is committed: "" or what is wrong with them.
  std::function<std::string(const std::vector<double>& values)> check;
};

class Learner {
 public:
  virtual ~Learner() = default;

  // Registry name ("bsac") and a one-line description for the start message.
  virtual std::string algorithm() const = 0;
  virtual std::string Summary() const = 0;
  virtual const Settings& settings() const = 0;
  virtual int obs_size() const = 0;
  virtual int action_size() const = 0;

  // Actions in tanh space [-1, 1], batch-major action[count x A], for obs[count x O]:
  // stochastic ones draw their noise from (seed, stream), deterministic ones are the policy's
  // mode.
  virtual void Act(const float* obs, int count, bool deterministic, uint64_t stream,
                   float* action) = 0;
  // The exploration action of env step `step` (all envs together): warm-up or policy.
  virtual void Explore(const float* obs, int count, int64_t step, float* action) = 0;
  // Steps from which Learn updates (before: collection only).
  virtual int64_t learning_starts() const = 0;
  virtual void Observe(const Transitions& t) = 0;
  // The updates due once `steps` env steps are done. Stops early when a guarded metric is not
  // finite (then Diverged() names it).
  virtual void Learn(int64_t steps) = 0;
  // The guarded metric that is not finite after the last update ("critic_loss"), or "". Called
  // after every update: the guarded columns are looked up once (a learner's columns do not
  // change), so that a check builds no column names.
  std::string Diverged() const;
  // The first network row whose parameters hold NaN or infinity, or "".
  std::string NonFiniteNetwork();

  // Metrics of the last update, one per column.
  virtual std::vector<MetricColumn> MetricColumns() const = 0;
  virtual std::vector<double> Metrics() const = 0;
  virtual void SetMetrics(const std::vector<double>& values) = 0;  // on resume

  virtual int64_t updates() const = 0;
  virtual void set_updates(int64_t n) = 0;

  // Every network, its optimiser state and target: what a checkpoint holds of the learner.
  virtual std::vector<NetworkRow> Networks() = 0;
  // Attributes describing the learner as a whole (written; not read back).
  virtual std::vector<FileAttribute> Attributes() const { return {}; }
  // Attributes that must match for a checkpoint to load into this learner; `absent` is the
  // value assumed for files that predate the attribute (empty: required).
  struct Identity {
    FileAttribute attribute;
    std::string absent;
    std::string hint;                    // how to load it instead, for the message
  };
  virtual std::vector<Identity> Identities() const { return {}; }
  // The structure text a checkpoint keeps at /bsn@toml (with its group /bsn), or "".
  virtual std::string StructureToml() const { return ""; }
  virtual std::vector<FileAttribute> StructureAttributes() const { return {}; }

  // The transitions kept for learning (off-policy learners), dumped with checkpoints for exact
  // resume; null when the learner keeps none.
  virtual ReplayBuffer* replay() { return nullptr; }
  // The learner's other state (above); a checkpoint holds exactly these arrays besides the
  // networks.
  virtual std::vector<StateArray> StateArrays() { return {}; }

 private:
  mutable std::vector<size_t> guards_;  // indices of the guarded metric columns
  mutable bool guards_known_ = false;
};

// The schedule of off-policy learners: once `steps` env steps are done (E = num_envs per
// step), the updates due are updates_per_step for every step from the one that reached
// learning_starts; 0 before.
int64_t UpdatesDue(int64_t steps, int64_t learning_starts, int num_envs, double updates_per_step);
// Uniform warm-up actions in [-1, 1] of env step `step`, a pure function of (seed, step).
void WarmupActions(float* action, int count, int action_size, uint64_t seed, int64_t step);
// The stream of env step t's exploration noise (algo/streams.h).
inline constexpr uint64_t ExplorationStream(int64_t step) {
  return streams::Stream(streams::Purpose::kExploration, static_cast<uint64_t>(step));
}

}  // namespace bsac::algo
