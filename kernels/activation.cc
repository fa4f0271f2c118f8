#include "kernels/activation.h"

// GCC 12 warns falsely inside its own AVX-512 min/max intrinsics, which Eigen's tanh clamps
// with (in Eigen's function when not inlined, so the whole file).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif

#include <Eigen/Core>

namespace bsac::kernels {
namespace {
using Array = Eigen::Map<Eigen::ArrayXf>;
using ConstArray = Eigen::Map<const Eigen::ArrayXf>;
}  // namespace

void ReluForward(float* y, const float* x, int64_t n) {
  // A plain loop: GCC 12 vectorises it, and Eigen's AVX-512 max trips a false
  // -Wmaybe-uninitialized in GCC 12's intrinsics header.
  for (int64_t i = 0; i < n; ++i) y[i] = x[i] > 0.0f ? x[i] : 0.0f;
}

void ReluBackward(float* dx, const float* dy, const float* y, int64_t n) {
  for (int64_t i = 0; i < n; ++i) dx[i] = y[i] > 0.0f ? dy[i] : 0.0f;
}

void TanhForward(float* y, const float* x, int64_t n) {
  // Eigen's vectorised rational approximation (within a few float ulps); libm's scalar tanhf
  // was a third of a PPO run.
  Array(y, n) = ConstArray(x, n).tanh();
}

void TanhBackward(float* dx, const float* dy, const float* y, int64_t n) {
  Array(dx, n) = ConstArray(dy, n) * (1.0f - ConstArray(y, n).square());
}

}  // namespace bsac::kernels
