// Rollout files ("bsac-rollout" v1, issue 3's trajectory recorder): T rows of states,
// observations, actions, rewards and flags of one env, written in row blocks as they come.
//
// Data flow: env step -> RolloutWriter::Append(rows) -> extendable chunked datasets in a
//            temporary file -> Close() (flush, fsync, rename);  ReadRollout(file) -> Rollout.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace bsac::io {

inline constexpr const char* kRolloutFormat = "bsac-rollout";
inline constexpr int kRolloutVersion = 1;

struct RolloutHeader {
  std::string env;      // task id
  uint64_t seed = 0;    // stored as int64 (the same 64 bits)
  int frame_skip = 1;
  int nq = 0, nv = 0, obs_size = 0, action_size = 0;
};

// Rows [t0, t0 + rows) of a rollout, row-major; every pointer holds `rows` rows.
struct RolloutRows {
  const double* qpos = nullptr;          // [rows x nq] state before the action
  const double* qvel = nullptr;          // [rows x nv]
  const float* obs = nullptr;            // [rows x O] before the action
  const float* action = nullptr;         // [rows x A]
  const double* reward = nullptr;        // [rows]
  const uint8_t* terminated = nullptr;   // [rows]
  const uint8_t* truncated = nullptr;    // [rows]
  const float* next_obs = nullptr;       // [rows x O] before any autoreset
  const int64_t* episode_step = nullptr; // [rows] 0 at an episode's first step
};

class H5File;

class RolloutWriter {
 public:
  // Starts the temporary file next to `path`.
  RolloutWriter(const std::string& path, const RolloutHeader& header);
  ~RolloutWriter();  // without Close(): removes the temporary file
  RolloutWriter(const RolloutWriter&) = delete;
  RolloutWriter& operator=(const RolloutWriter&) = delete;

  void Append(int64_t rows, const RolloutRows& data);
  int64_t rows() const { return rows_; }
  // Finishes the file (attribute "steps" = rows written) and renames it to `path`.
  void Close();

 private:
  std::string path_, tmp_;
  RolloutHeader header_;
  std::unique_ptr<H5File> file_;
  int64_t rows_ = 0;
};

// A whole rollout file in memory (checked: format, version, every dataset with T rows).
struct Rollout {
  RolloutHeader header;
  int64_t steps = 0;  // T
  std::vector<double> qpos, qvel, reward;
  std::vector<float> obs, action, next_obs;
  std::vector<uint8_t> terminated, truncated;
  std::vector<int64_t> episode_step;
};
Rollout ReadRollout(const std::string& path);

}  // namespace bsac::io
