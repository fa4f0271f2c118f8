// Replay dump files ("bsac-replay" v1): a replay ring's arrays in HDF5, written and read in
// row blocks (chunked, deflate, checksummed), so that a 1e6 x 376 Humanoid buffer never needs
// a second copy in memory. Knows named columns, not the buffer (engine/checkpoint.h maps one).
//
// Data flow: ring arrays -> ReplayDumpWriter::Write(column, first row, rows) -> temporary file
//            -> Commit (flush, fsync, rename);  file -> ReplayDumpReader (validated) -> Read.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace bsac::io {

inline constexpr const char* kReplayFormat = "bsac-replay";
inline constexpr int kReplayVersion = 1;

struct ReplayDumpHeader {
  int obs_size = 0, action_size = 0, num_envs = 1;
  int64_t capacity = 0;        // ring slots
  int64_t final_capacity = 0;  // rows of the final-observation ring
  int64_t added = 0;           // transitions ever added
  int64_t final_added = 0;     // final observations ever stored
  int64_t size() const { return added < capacity ? added : capacity; }
  int64_t final_rows() const { return final_added < final_capacity ? final_added : final_capacity; }
};

// Datasets of a dump (rows, row shape, dtype):
enum class ReplayColumn {
  kObs,          // obs          [size, O]  float32, by slot
  kAction,       // action       [size, A]  float32
  kReward,       // reward       [size]     float32
  kTerminated,   // terminated   [size]     uint8
  kTruncated,    // truncated    [size]     uint8
  kFinalIndex,   // final_index  [size]     int64: -1, or ever-added row of its final obs
  kFinalObs,     // final_obs    [final_rows, O] float32
  kFinalOwner,   // final_owner  [final_rows]    int64: the slot a final row belongs to
  kHeadNextObs,  // head_next_obs [E, O]    float32: next obs of each env's newest slot
};
const char* ColumnName(ReplayColumn column);

class H5File;

class ReplayDumpWriter {
 public:
  // Creates the temporary file next to `path` with all datasets sized from `header`.
  ReplayDumpWriter(const std::string& path, const ReplayDumpHeader& header);
  ~ReplayDumpWriter();  // without Commit(): removes the temporary file
  ReplayDumpWriter(const ReplayDumpWriter&) = delete;
  ReplayDumpWriter& operator=(const ReplayDumpWriter&) = delete;

  // Writes rows [first, first + rows) of a column; `data` has the column's dtype.
  void Write(ReplayColumn column, int64_t first, int64_t rows, const void* data);
  // Checks every row of every column was written, then renames the file to `path`.
  void Commit();

  static constexpr int64_t kChunkRows = 1024;

 private:
  std::string path_, tmp_;
  ReplayDumpHeader header_;
  std::unique_ptr<H5File> file_;
  int64_t written_[9] = {};
};

class ReplayDumpReader {
 public:
  // Opens and validates format, version, header and every dataset's shape and dtype.
  explicit ReplayDumpReader(const std::string& path);
  ~ReplayDumpReader();
  const ReplayDumpHeader& header() const { return header_; }
  void Read(ReplayColumn column, int64_t first, int64_t rows, void* out) const;

 private:
  ReplayDumpHeader header_;
  std::unique_ptr<H5File> file_;
};

}  // namespace bsac::io
