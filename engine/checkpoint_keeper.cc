#include "engine/checkpoint_keeper.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "io/h5_file.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;

// The step of "checkpoint-<step>.h5", or -1.
int64_t StepOf(const std::string& name) {
  const std::string prefix = "checkpoint-", suffix = ".h5";
  if (name.size() <= prefix.size() + suffix.size() || name.rfind(prefix, 0) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return -1;
  }
  const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 18) return -1;
  return std::stoll(digits);
}

}  // namespace

CheckpointKeeper::CheckpointKeeper(std::string folder, int keep_last)
    : folder_(std::move(folder)), keep_last_(std::max(1, keep_last)) {
  fs::create_directories(folder_);
  io::RemoveStaleTemporaries(folder_);
  if (fs::exists(BestPath())) {
    try {
      const double r = ReadCheckpointInfo(BestPath()).eval_return;
      if (!std::isnan(r)) best_return_ = r;
    } catch (const std::exception&) {
      // An unreadable best.h5 is replaced by the next evaluated checkpoint.
    }
  }
}

std::vector<std::string> CheckpointKeeper::List(const std::string& folder) {
  std::vector<std::pair<int64_t, std::string>> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const int64_t step = StepOf(e.path().filename().string());
    if (step >= 0) found.emplace_back(step, e.path().string());
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& [s, p] : found) out.push_back(std::move(p));
  return out;
}

std::optional<std::string> CheckpointKeeper::Latest(const std::string& folder) {
  const std::vector<std::string> all = List(folder);
  if (all.empty()) return std::nullopt;
  return all.back();
}

std::string CheckpointKeeper::Save(algo::Learner& learner, const CheckpointInfo& info) {
  const std::string path = folder_ + "/checkpoint-" + std::to_string(info.step) + ".h5";
  SaveCheckpoint(path, learner, info);
  if (!std::isnan(info.eval_return) && info.eval_return > best_return_) {
    // A hard link is atomic and free; where links are refused, write a second copy.
    const std::string tmp = io::TemporaryPath(BestPath());
    std::remove(tmp.c_str());
    if (link(path.c_str(), tmp.c_str()) == 0) {
      io::CommitRename(tmp, BestPath());
    } else {
      SaveCheckpoint(BestPath(), learner, info);
    }
    best_return_ = info.eval_return;
  }
  std::vector<std::string> all = List(folder_);
  for (size_t i = 0; i + keep_last_ < all.size(); ++i) std::remove(all[i].c_str());
  return path;
}

}  // namespace bsac::engine
