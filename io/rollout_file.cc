#include "io/rollout_file.h"

#include <cstdio>

#include "io/h5_file.h"

namespace bsac::io {
namespace {

constexpr int64_t kChunkRows = 1024;

}  // namespace

RolloutWriter::RolloutWriter(const std::string& path, const RolloutHeader& header)
    : path_(path), tmp_(TemporaryPath(path)), header_(header) {
  if (header.nq <= 0 || header.nv <= 0 || header.obs_size <= 0 || header.action_size <= 0 ||
      header.frame_skip <= 0) {
    throw H5Error("rollout file " + path + ": nq, nv, obs and action sizes and frame_skip "
                  "must be positive");
  }
  file_ = std::make_unique<H5File>(H5File::Create(tmp_));
  try {
    H5File& f = *file_;
    f.SetString("/", "format", kRolloutFormat);
    f.SetInt("/", "version", kRolloutVersion);
    f.SetString("/", "env", header.env);
    f.SetInt("/", "seed", static_cast<int64_t>(header.seed));
    f.SetInt("/", "frame_skip", header.frame_skip);
    const DatasetOptions grow{.chunk_rows = kChunkRows, .deflate = 4, .extendable = true};
    f.CreateDataset("qpos", DType::kFloat64, {0, header.nq}, grow);
    f.CreateDataset("qvel", DType::kFloat64, {0, header.nv}, grow);
    f.CreateDataset("obs", DType::kFloat32, {0, header.obs_size}, grow);
    f.CreateDataset("action", DType::kFloat32, {0, header.action_size}, grow);
    f.CreateDataset("reward", DType::kFloat64, {0}, grow);
    f.CreateDataset("terminated", DType::kUint8, {0}, grow);
    f.CreateDataset("truncated", DType::kUint8, {0}, grow);
    f.CreateDataset("next_obs", DType::kFloat32, {0, header.obs_size}, grow);
    f.CreateDataset("episode_step", DType::kInt64, {0}, grow);
  } catch (...) {
    file_.reset();
    std::remove(tmp_.c_str());
    throw;
  }
}

RolloutWriter::~RolloutWriter() {
  if (file_ != nullptr) {
    file_.reset();
    std::remove(tmp_.c_str());
  }
}

void RolloutWriter::Append(int64_t rows, const RolloutRows& d) {
  if (file_ == nullptr) throw H5Error("rollout file " + path_ + ": Append after Close()");
  if (d.qpos == nullptr || d.qvel == nullptr || d.obs == nullptr || d.action == nullptr ||
      d.reward == nullptr || d.terminated == nullptr || d.truncated == nullptr ||
      d.next_obs == nullptr || d.episode_step == nullptr) {
    throw H5Error("rollout file " + path_ + ": Append needs every column");
  }
  H5File& f = *file_;
  f.WriteRows("qpos", DType::kFloat64, d.qpos, rows_, rows);
  f.WriteRows("qvel", DType::kFloat64, d.qvel, rows_, rows);
  f.WriteRows("obs", DType::kFloat32, d.obs, rows_, rows);
  f.WriteRows("action", DType::kFloat32, d.action, rows_, rows);
  f.WriteRows("reward", DType::kFloat64, d.reward, rows_, rows);
  f.WriteRows("terminated", DType::kUint8, d.terminated, rows_, rows);
  f.WriteRows("truncated", DType::kUint8, d.truncated, rows_, rows);
  f.WriteRows("next_obs", DType::kFloat32, d.next_obs, rows_, rows);
  f.WriteRows("episode_step", DType::kInt64, d.episode_step, rows_, rows);
  rows_ += rows;
}

void RolloutWriter::Close() {
  if (file_ == nullptr) return;
  file_->SetInt("/", "steps", rows_);
  file_->Flush();
  file_->Close();
  file_.reset();
  CommitRename(tmp_, path_);
}

Rollout ReadRollout(const std::string& path) {
  const H5File f = H5File::Open(path);
  if (!f.HasAttribute("/", "format") || f.GetString("/", "format") != kRolloutFormat) {
    throw H5Error(path + " is not a rollout file (its root attribute 'format' is not '" +
                  std::string(kRolloutFormat) + "')");
  }
  if (const int64_t v = f.GetInt("/", "version"); v != kRolloutVersion) {
    throw H5Error(path + " is a rollout file of version " + std::to_string(v) +
                  "; this build reads version " + std::to_string(kRolloutVersion));
  }
  Rollout r;
  r.header.env = f.GetString("/", "env");
  r.header.seed = static_cast<uint64_t>(f.GetInt("/", "seed"));
  r.header.frame_skip = static_cast<int>(f.GetInt("/", "frame_skip"));
  const int64_t t = r.steps = f.GetInt("/", "steps");
  const auto width = [&](const std::string& name) {
    const Shape s = f.DatasetShape(name);
    if (s.size() != 2) {
      throw H5Error("dataset '/" + name + "' in " + path + " has shape " + ToString(s) +
                    ", expected [T, n]");
    }
    return static_cast<int>(s[1]);
  };
  r.header.nq = width("qpos");
  r.header.nv = width("qvel");
  r.header.obs_size = width("obs");
  r.header.action_size = width("action");
  r.qpos = f.Read<double>("qpos", {t, r.header.nq});
  r.qvel = f.Read<double>("qvel", {t, r.header.nv});
  r.obs = f.Read<float>("obs", {t, r.header.obs_size});
  r.action = f.Read<float>("action", {t, r.header.action_size});
  r.reward = f.Read<double>("reward", {t});
  r.terminated = f.Read<uint8_t>("terminated", {t});
  r.truncated = f.Read<uint8_t>("truncated", {t});
  r.next_obs = f.Read<float>("next_obs", {t, r.header.obs_size});
  r.episode_step = f.Read<int64_t>("episode_step", {t});
  return r;
}

}  // namespace bsac::io
