// Running mean and variance of a stream of vectors, updated one batch at a time with the
// parallel formula of Chan et al.: gym's RunningMeanStd (NormalizeObservation and
// NormalizeReward), which PPO's observation and reward normalisation use.
//
//   delta = batch_mean - mean;  total = count + n
//   mean += delta n / total
//   var   = (var count + batch_var n + delta^2 count n / total) / total   (population variances)
//   count = total
//
// It starts from mean 0, var 1 and count 1e-4 (gym's epsilon), which a first batch outweighs.
#pragma once

#include <cstdint>
#include <vector>

namespace bsac::algo {

class RunningMeanStd {
 public:
  static constexpr double kInitialCount = 1e-4;

  RunningMeanStd() = default;
  explicit RunningMeanStd(int size);

  // Adds `rows` vectors, batch-major x[rows x size] (float or double).
  void Update(const float* x, int rows);
  void Update(const double* x, int rows);

  int size() const { return static_cast<int>(mean_.size()); }
  std::vector<double>& mean() { return mean_; }
  std::vector<double>& var() { return var_; }
  double& count() { return count_; }
  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& var() const { return var_; }
  double count() const { return count_; }

 private:
  template <typename T>
  void UpdateRows(const T* x, int rows);

  std::vector<double> mean_, var_;
  double count_ = kInitialCount;
  std::vector<double> batch_mean_, batch_var_;
};

}  // namespace bsac::algo
