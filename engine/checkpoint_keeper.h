// The checkpoints of a run folder: the last K "checkpoint-<step>.h5" plus "best.h5", the one
// with the highest evaluation return so far (NaN returns never count as best); temporaries of
// writers that died are removed when a keeper opens the folder.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "engine/checkpoint.h"

namespace bsac::engine {

class CheckpointKeeper {
 public:
  // Creates `folder` when missing; removes temporaries of dead writers; reads best.h5's return.
  explicit CheckpointKeeper(std::string folder, int keep_last = 3);

  // Saves checkpoint-<info.step>.h5, updates best.h5 when info.eval_return beats the best,
  // then removes the oldest beyond keep_last. Returns the path written.
  std::string Save(algo::Learner& learner, const CheckpointInfo& info);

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

}  // namespace bsac::engine
