#include "kernels/loss.h"

#include <Eigen/Core>

namespace bsac::kernels {

double SquaredErrorSum(float* grad, const float* pred, const float* target, int64_t n,
                       float inv_batch, double sum) {
  for (int64_t i = 0; i < n; ++i) {
    const float diff = pred[i] - target[i];
    sum += double{diff} * diff;
    if (grad != nullptr) grad[i] = 2.0f * diff * inv_batch;
  }
  return sum;
}

double MseLoss(float* grad, const float* pred, const float* target, int64_t n) {
  return SquaredErrorSum(grad, pred, target, n, 1.0f / static_cast<float>(n)) /
         static_cast<double>(n);
}

void PolyakUpdate(float* target, const float* source, int64_t n, float tau) {
  Eigen::Map<Eigen::ArrayXf> t(target, n);
  t = (1.0f - tau) * t + tau * Eigen::Map<const Eigen::ArrayXf>(source, n);
}

double SquaredNorm(const float* v, int64_t n) {
  return Eigen::Map<const Eigen::ArrayXf>(v, n).cast<double>().square().sum();
}

}  // namespace bsac::kernels
