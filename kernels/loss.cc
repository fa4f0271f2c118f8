#include "kernels/loss.h"

#include <Eigen/Core>
#include <cmath>

namespace bsac::kernels {

double MseLoss(float* grad, const float* pred, const float* target, int64_t n, float scale) {
  double sum = 0.0;
  const float g = 2.0f * scale / static_cast<float>(n);
  for (int64_t i = 0; i < n; ++i) {
    const float diff = pred[i] - target[i];
    sum += double{diff} * diff;
    if (grad != nullptr) grad[i] = g * diff;
  }
  return sum / static_cast<double>(n);
}

double HuberLoss(float* grad, const float* pred, const float* target, int64_t n, float delta,
                 float scale) {
  double sum = 0.0;
  const float g = scale / static_cast<float>(n);
  for (int64_t i = 0; i < n; ++i) {
    const float diff = pred[i] - target[i];
    const float magnitude = std::abs(diff);
    if (magnitude <= delta) {
      sum += 0.5 * double{diff} * diff;
      if (grad != nullptr) grad[i] = g * diff;
    } else {
      sum += double{delta} * (magnitude - 0.5 * double{delta});
      if (grad != nullptr) grad[i] = g * std::copysign(delta, diff);
    }
  }
  return sum / static_cast<double>(n);
}

void PolyakUpdate(float* target, const float* source, int64_t n, float tau) {
  Eigen::Map<Eigen::ArrayXf> t(target, n);
  t = (1.0f - tau) * t + tau * Eigen::Map<const Eigen::ArrayXf>(source, n);
}

double SquaredNorm(const float* v, int64_t n) {
  return Eigen::Map<const Eigen::ArrayXf>(v, n).cast<double>().square().sum();
}

}  // namespace bsac::kernels
