#include "algo/learner.h"

#include <cmath>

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

}  // namespace bsac::algo
