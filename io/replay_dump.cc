#include "io/replay_dump.h"

#include <cstdio>

#include "io/h5_file.h"

namespace bsac::io {
namespace {

constexpr int kColumns = 9;

struct ColumnSpec {
  const char* name;
  DType type;
};

ColumnSpec Spec(ReplayColumn column) {
  switch (column) {
    case ReplayColumn::kObs: return {"obs", DType::kFloat32};
    case ReplayColumn::kAction: return {"action", DType::kFloat32};
    case ReplayColumn::kReward: return {"reward", DType::kFloat32};
    case ReplayColumn::kTerminated: return {"terminated", DType::kUint8};
    case ReplayColumn::kTruncated: return {"truncated", DType::kUint8};
    case ReplayColumn::kFinalIndex: return {"final_index", DType::kInt64};
    case ReplayColumn::kFinalObs: return {"final_obs", DType::kFloat32};
    case ReplayColumn::kFinalOwner: return {"final_owner", DType::kInt64};
    case ReplayColumn::kHeadNextObs: return {"head_next_obs", DType::kFloat32};
  }
  return {"?", DType::kUint8};
}

Shape ColumnShape(ReplayColumn column, const ReplayDumpHeader& h) {
  switch (column) {
    case ReplayColumn::kObs: return {h.size(), h.obs_size};
    case ReplayColumn::kAction: return {h.size(), h.action_size};
    case ReplayColumn::kReward:
    case ReplayColumn::kTerminated:
    case ReplayColumn::kTruncated:
    case ReplayColumn::kFinalIndex: return {h.size()};
    case ReplayColumn::kFinalObs: return {h.final_rows(), h.obs_size};
    case ReplayColumn::kFinalOwner: return {h.final_rows()};
    case ReplayColumn::kHeadNextObs: return {h.num_envs, h.obs_size};
  }
  return {};
}

constexpr const char* kNextObsRule =
    "next obs of slot s: final_obs[final_index[s] % final_capacity] if final_index[s] >= 0 "
    "(valid while final_owner of that row is s); else head_next_obs[s - b] if "
    "b <= s < b + num_envs with b = (added - num_envs) % capacity; else obs[(s + num_envs) % "
    "capacity]";

}  // namespace

const char* ColumnName(ReplayColumn column) { return Spec(column).name; }

ReplayDumpWriter::ReplayDumpWriter(const std::string& path, const ReplayDumpHeader& header)
    : path_(path), tmp_(TemporaryPath(path)), header_(header) {
  if (header.obs_size <= 0 || header.action_size <= 0 || header.num_envs <= 0 ||
      header.capacity <= 0 || header.final_capacity <= 0 || header.added < 0 ||
      header.final_added < 0) {
    throw H5Error("replay dump " + path + ": sizes must be positive and counters non-negative");
  }
  file_ = std::make_unique<H5File>(H5File::Create(tmp_));
  try {
    H5File& f = *file_;
    f.SetString("/", "format", kReplayFormat);
    f.SetInt("/", "version", kReplayVersion);
    f.SetInt("/", "obs_size", header.obs_size);
    f.SetInt("/", "action_size", header.action_size);
    f.SetInt("/", "num_envs", header.num_envs);
    f.SetInt("/", "capacity", header.capacity);
    f.SetInt("/", "final_capacity", header.final_capacity);
    f.SetInt("/", "added", header.added);
    f.SetInt("/", "final_added", header.final_added);
    f.SetInt("/", "size", header.size());
    f.SetInt("/", "position", header.added % header.capacity);
    f.SetString("/", "next_obs_rule", kNextObsRule);
    for (int c = 0; c < kColumns; ++c) {
      const auto column = static_cast<ReplayColumn>(c);
      f.CreateDataset(Spec(column).name, Spec(column).type, ColumnShape(column, header),
                      {.chunk_rows = kChunkRows, .deflate = 4});
    }
  } catch (...) {
    file_.reset();
    std::remove(tmp_.c_str());
    throw;
  }
}

ReplayDumpWriter::~ReplayDumpWriter() {
  if (file_ != nullptr) {
    file_.reset();
    std::remove(tmp_.c_str());
  }
}

void ReplayDumpWriter::Write(ReplayColumn column, int64_t first, int64_t rows, const void* data) {
  if (file_ == nullptr) throw H5Error("replay dump " + path_ + ": write after Commit()");
  const ColumnSpec spec = Spec(column);
  file_->WriteRows(spec.name, spec.type, data, first, rows);
  written_[static_cast<int>(column)] += rows;
}

void ReplayDumpWriter::Commit() {
  if (file_ == nullptr) throw H5Error("replay dump " + path_ + ": Commit() twice");
  for (int c = 0; c < kColumns; ++c) {
    const auto column = static_cast<ReplayColumn>(c);
    const int64_t rows = ColumnShape(column, header_)[0];
    if (written_[c] != rows) {
      throw H5Error("replay dump " + path_ + ": " + std::to_string(written_[c]) + " of " +
                    std::to_string(rows) + " rows of '" + Spec(column).name + "' written");
    }
  }
  file_->Flush();
  file_->Close();
  file_.reset();
  CommitRename(tmp_, path_);
}

ReplayDumpReader::ReplayDumpReader(const std::string& path)
    : file_(std::make_unique<H5File>(H5File::Open(path))) {
  const H5File& f = *file_;
  if (!f.HasAttribute("/", "format") || f.GetString("/", "format") != kReplayFormat) {
    throw H5Error(path + " is not a replay dump (its root attribute 'format' is not '" +
                  std::string(kReplayFormat) + "')");
  }
  const int64_t version = f.GetInt("/", "version");
  if (version != kReplayVersion) {
    throw H5Error(path + " is a replay dump of version " + std::to_string(version) +
                  "; this build reads version " + std::to_string(kReplayVersion));
  }
  header_.obs_size = static_cast<int>(f.GetInt("/", "obs_size"));
  header_.action_size = static_cast<int>(f.GetInt("/", "action_size"));
  header_.num_envs = static_cast<int>(f.GetInt("/", "num_envs"));
  header_.capacity = f.GetInt("/", "capacity");
  header_.final_capacity = f.GetInt("/", "final_capacity");
  header_.added = f.GetInt("/", "added");
  header_.final_added = f.GetInt("/", "final_added");
  if (header_.obs_size <= 0 || header_.action_size <= 0 || header_.num_envs <= 0 ||
      header_.capacity <= 0 || header_.final_capacity <= 0 || header_.added < 0 ||
      header_.final_added < 0) {
    throw H5Error(path + ": replay dump header has non-positive sizes or negative counters");
  }
  for (int c = 0; c < kColumns; ++c) {
    const auto column = static_cast<ReplayColumn>(c);
    const Shape expected = ColumnShape(column, header_);
    const std::string name = Spec(column).name;
    if (f.DatasetShape(name) != expected) {
      throw H5Error("dataset '/" + name + "' in " + path + " has shape " +
                    ToString(f.DatasetShape(name)) + ", expected " + ToString(expected) +
                    " from the header");
    }
    if (f.DatasetType(name) != Spec(column).type) {
      throw H5Error("dataset '/" + name + "' in " + path + " has type " +
                    ToString(f.DatasetType(name)) + ", expected " + ToString(Spec(column).type));
    }
  }
}

ReplayDumpReader::~ReplayDumpReader() = default;

void ReplayDumpReader::Read(ReplayColumn column, int64_t first, int64_t rows, void* out) const {
  const ColumnSpec spec = Spec(column);
  file_->ReadRows(spec.name, spec.type, out, first, rows);
}

}  // namespace bsac::io
