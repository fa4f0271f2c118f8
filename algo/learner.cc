#include "algo/learner.h"

#include <cmath>

#include "kernels/rng.h"

namespace bsac::algo {

std::string Learner::Diverged() const {
  const std::vector<MetricColumn> cols = MetricColumns();
  const std::vector<double> v = Metrics();
  for (size_t i = 0; i < cols.size() && i < v.size(); ++i) {
    if (cols[i].guard && !std::isfinite(v[i])) return cols[i].name;
  }
  return "";
}

std::string Learner::NonFiniteNetwork() {
  for (const NetworkRow& row : Networks()) {
    for (int64_t i = 0; i < row.size; ++i) {
      if (!std::isfinite(row.params[i])) return row.name;
    }
  }
  return "";
}

int64_t UpdatesDue(int64_t steps, int64_t learning_starts, int num_envs, double updates_per_step) {
  if (steps < learning_starts) return 0;
  return static_cast<int64_t>(std::floor((steps - learning_starts + num_envs) * updates_per_step));
}

void WarmupActions(float* action, int count, int action_size, uint64_t seed, int64_t step) {
  constexpr uint64_t kWarmupStream = 0x52414e44;
  kernels::FillUniform(action, int64_t{count} * action_size, -1.0f, 1.0f, seed, kWarmupStream,
                       static_cast<uint64_t>(step) * action_size);
}

}  // namespace bsac::algo
