#include "kernels/tanh_gaussian.h"

#include <algorithm>
#include <cmath>

#include "kernels/x86/simd.h"

namespace bsac::kernels {
namespace {

using simd::kHalfLog2Pi;
using simd::kLog2;

template <typename T>
T Softplus(T x) {
  return std::max(x, T{0}) + std::log1p(std::exp(-std::abs(x)));
}

// log(1 - tanh(u)^2), stable for any u.
template <typename T>
T LogOneMinusTanhSquared(T u) {
  return T{2} * (static_cast<T>(kLog2) - u - Softplus(T{-2} * u));
}

}  // namespace

void TanhGaussianForward(float* action, float* pre_tanh, float* log_prob, const float* mean,
                         const float* log_std, const float* noise, int a, int batch,
                         LogStdBounds bounds) {
  if (log_prob != nullptr) std::fill(log_prob, log_prob + batch, 0.0f);
  // The sampling path (every update) in vectors where the instruction set has them; the
  // deterministic one (acting, evaluation: a few elements) stays on the scalar loop below, so
  // that its action is std::tanh(mean) exactly.
  if (simd::TanhGaussianSample(action, pre_tanh, log_prob, mean, log_std, noise, a, batch,
                               bounds)) {
    return;
  }
  for (int d = 0; d < a; ++d) {
    const int row = d * batch;
    for (int b = 0; b < batch; ++b) {
      const int i = row + b;
      const float l = std::clamp(log_std[i], bounds.min, bounds.max);
      const float e = noise == nullptr ? 0.0f : noise[i];
      const float u = noise == nullptr ? mean[i] : mean[i] + std::exp(l) * e;
      pre_tanh[i] = u;
      action[i] = std::tanh(u);
      if (log_prob != nullptr) {
        log_prob[b] += -0.5f * e * e - l - static_cast<float>(kHalfLog2Pi) -
                       LogOneMinusTanhSquared(u);
      }
    }
  }
}

void TanhGaussianBackward(float* dmean, float* dlog_std, const float* daction,
                          const float* dlog_prob, const float* action, const float* log_std,
                          const float* noise, int a, int batch, LogStdBounds bounds) {
  for (int d = 0; d < a; ++d) {
    const int row = d * batch;
    for (int b = 0; b < batch; ++b) {
      const int i = row + b;
      const float act = action[i];
      const float dlp = dlog_prob == nullptr ? 0.0f : dlog_prob[b];
      // d/du: through a = tanh(u) (da/du = 1 - a^2) and through -log(1 - tanh(u)^2) (= 2a).
      const float du = (daction == nullptr ? 0.0f : daction[i] * (1.0f - act * act)) +
                       dlp * 2.0f * act;
      dmean[i] = du;
      const float r = log_std[i];
      const bool inside = r >= bounds.min && r <= bounds.max;
      const float l = std::clamp(r, bounds.min, bounds.max);
      const float e = noise == nullptr ? 0.0f : noise[i];
      // u = m + exp(l) e, and log p has the term -l.
      dlog_std[i] = inside ? du * std::exp(l) * e - dlp : 0.0f;
    }
  }
}

void TanhGaussianForwardReference(double* action, double* log_prob, const double* mean,
                                  const double* log_std, const double* noise, int a, int batch,
                                  LogStdBounds bounds) {
  for (int b = 0; b < batch; ++b) log_prob[b] = 0.0;
  for (int d = 0; d < a; ++d) {
    for (int b = 0; b < batch; ++b) {
      const int i = d * batch + b;
      const double l = std::clamp(log_std[i], double{bounds.min}, double{bounds.max});
      const double e = noise == nullptr ? 0.0 : noise[i];
      const double u = mean[i] + std::exp(l) * e;
      action[i] = std::tanh(u);
      log_prob[b] += -0.5 * e * e - l - kHalfLog2Pi - LogOneMinusTanhSquared(u);
    }
  }
}

}  // namespace bsac::kernels
