// Checkpoints of a run, as self-describing HDF5 files (schema: docs/checkpoint-format.md). The
// schema is one loop over the learner's network rows (algo/learner.h): each row's readable
// tensors, its target's, its Adam moments and step; the rest is the run's metadata.
//
// Data flow: Learner::Networks() (flat arrays + readable tensor maps) -> io::AtomicWrite -> file;
//            file -> validate (format, version, algorithm, task, structure, identities, every
//            path and shape) -> temporaries -> commit into the learner (all or nothing).
// Adam moments are stored per tensor under /optimizer/<net>/{m,v}/ in the same layout as the
// weights, so that `m` of /actor/hip/layer0/weight is /optimizer/actor/m/hip/layer0/weight.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "algo/learner.h"

namespace bsac::engine {

inline constexpr const char* kCheckpointFormat = "bsac-checkpoint";
inline constexpr int kCheckpointVersion = 1;

// What a checkpoint holds besides the learner's tensors.
struct CheckpointInfo {
  std::string algorithm;             // Save takes it from the learner; "bsac" in older files
  std::string task_id;               // e.g. "Hopper-v2"
  int obs_size = 0;                  // Save takes these two from the learner
  int action_size = 0;
  std::vector<double> action_low;    // [A] task bounds
  std::vector<double> action_high;   // [A]
  std::string bsn_toml;              // Save takes it from the learner's structure ("" if none)
  std::string config_toml;           // the resolved run configuration
  int64_t step = 0;                  // env steps
  int64_t episode = 0;               // finished episodes
  int64_t updates = 0;               // Save takes it from learner.updates()
  double eval_return = std::numeric_limits<double>::quiet_NaN();  // NaN: not evaluated
  std::string trainer_state;         // opaque bytes (RNG and env states) for the trainer
  std::string engine_version;        // empty: this build's
  std::string mujoco_version;        // e.g. "2.2.2"
};

// Writes `learner` and `info` to `path` atomically (temporary file, fsync, rename): a crash at
// any moment leaves the previous file at `path` intact. Throws io::H5Error on I/O failure.
void SaveCheckpoint(const std::string& path, algo::Learner& learner, const CheckpointInfo& info);

// Loads a checkpoint into `learner`, which must be of the same algorithm, observation and action
// sizes, structure (BSN), identities (e.g. the critic variant) and network shapes (and for the
// task `expected_task`, when not empty). Validates format, version, and the presence and shape
// of every tensor; an unknown or missing tensor, a damaged, truncated or foreign file throws
// std::runtime_error naming the path inside the file, and leaves `learner` untouched. `info`
// (may be null) receives the metadata.
void LoadCheckpoint(const std::string& path, algo::Learner& learner, CheckpointInfo* info,
                    const std::string& expected_task = "");

// Reads only the metadata (validating format and version).
CheckpointInfo ReadCheckpointInfo(const std::string& path);

}  // namespace bsac::engine
