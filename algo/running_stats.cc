#include "algo/running_stats.h"

#include <stdexcept>

namespace bsac::algo {

RunningMeanStd::RunningMeanStd(int size)
    : mean_(size, 0.0), var_(size, 1.0), batch_mean_(size), batch_var_(size) {}

template <typename T>
void RunningMeanStd::UpdateRows(const T* x, int rows) {
  if (rows <= 0) throw std::invalid_argument("RunningMeanStd: a batch needs at least one row");
  const int n = size();
  // Two passes over the batch, as numpy's mean and var.
  for (int j = 0; j < n; ++j) {
    double s = 0;
    for (int r = 0; r < rows; ++r) s += x[int64_t{r} * n + j];
    batch_mean_[j] = s / rows;
  }
  for (int j = 0; j < n; ++j) {
    double s = 0;
    for (int r = 0; r < rows; ++r) {
      const double d = x[int64_t{r} * n + j] - batch_mean_[j];
      s += d * d;
    }
    batch_var_[j] = s / rows;
  }
  const double total = count_ + rows;
  for (int j = 0; j < n; ++j) {
    const double delta = batch_mean_[j] - mean_[j];
    mean_[j] += delta * rows / total;
    const double m2 = var_[j] * count_ + batch_var_[j] * rows + delta * delta * count_ * rows / total;
    var_[j] = m2 / total;
  }
  count_ = total;
}

void RunningMeanStd::Update(const float* x, int rows) { UpdateRows(x, rows); }
void RunningMeanStd::Update(const double* x, int rows) { UpdateRows(x, rows); }

}  // namespace bsac::algo
