// Checkpoints and replay dumps of a BSAC run, as self-describing HDF5 files
// (schema: docs/checkpoint-format.md).
//
// Data flow: BsacLearner arenas (fused, padded) -> per-node / per-critic readable tensors
//            (layer0 = state rows + parent-action columns, ...) -> io::AtomicWrite -> file;
//            file -> validate (format, version, task, BSN, every path and shape) -> temporaries
//            -> commit into the learner (all or nothing).
// Adam moments are stored per tensor under /optimizer/<net>/{m,v}/ in the same layout as the
// weights, so that `m` of /actor/hip/layer0/weight is /optimizer/actor/m/hip/layer0/weight.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "algo/bsac.h"
#include "algo/replay.h"

namespace bsac::engine {

inline constexpr const char* kCheckpointFormat = "bsac-checkpoint";
inline constexpr int kCheckpointVersion = 1;

// What a checkpoint holds besides the learner's tensors.
struct CheckpointInfo {
  std::string task_id;               // e.g. "Hopper-v2"
  int obs_size = 0;                  // Save takes these two from the learner
  int action_size = 0;
  std::vector<double> action_low;    // [A] task bounds
  std::vector<double> action_high;   // [A]
  std::string bsn_toml;              // Save takes it from the learner's spec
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
void SaveCheckpoint(const std::string& path, algo::BsacLearner& learner,
                    const CheckpointInfo& info);

// Loads a checkpoint into `learner`, which must have the same observation and action sizes,
// BSN, hidden width and temperature count (and the task `expected_task`, when not empty).
// Validates format, version, and the presence and shape of every tensor; an unknown or missing
// tensor, a damaged, truncated or foreign file throws std::runtime_error naming the path inside
// the file, and leaves `learner` untouched. `info` (may be null) receives the metadata.
void LoadCheckpoint(const std::string& path, algo::BsacLearner& learner, CheckpointInfo* info,
                    const std::string& expected_task = "");

// Reads only the metadata (validating format and version).
CheckpointInfo ReadCheckpointInfo(const std::string& path);

// Keeps the last `keep_last` checkpoints "checkpoint-<step>.h5" of a run folder plus "best.h5",
// the one with the highest evaluation return so far (NaN returns never count as best).
class CheckpointKeeper {
 public:
  // Creates `folder` when missing; removes temporaries of dead writers; reads best.h5's return.
  explicit CheckpointKeeper(std::string folder, int keep_last = 3);

  // Saves checkpoint-<info.step>.h5, updates best.h5 when info.eval_return beats the best,
  // then removes the oldest beyond keep_last. Returns the path written.
  std::string Save(algo::BsacLearner& learner, const CheckpointInfo& info);

  const std::string& folder() const { return folder_; }
  std::string BestPath() const { return folder_ + "/best.h5"; }
  double best_return() const { return best_return_; }

  // checkpoint-<step>.h5 files of a folder, by increasing step.
  static std::vector<std::string> List(const std::string& folder);
  // The newest checkpoint of a folder (highest step), if any.
  static std::optional<std::string> Latest(const std::string& folder);

 private:
  std::string folder_;
  int keep_last_;
  double best_return_ = -std::numeric_limits<double>::infinity();
};

// Replay dumps (io/replay_dump.h's format): the buffer's ring, written in row blocks so that a
// million-row Humanoid buffer needs no second copy in memory; atomic like checkpoints.
void SaveReplayDump(const std::string& path, const algo::ReplayBuffer& buffer);
// A buffer equal to the dumped one (sampling gives the same batches). Throws on a damaged or
// inconsistent file.
algo::ReplayBuffer LoadReplayDump(const std::string& path);

}  // namespace bsac::engine
