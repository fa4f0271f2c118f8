// Element-wise activations over n contiguous floats, forward and backward.
#pragma once

#include <cstdint>

namespace bsac::kernels {

// y = max(x, 0); y may alias x.
void ReluForward(float* y, const float* x, int64_t n);
// dx = dy * (y > 0), from the forward's output y; dx may alias dy. At the kink x = 0 the
// gradient is 0, as in PyTorch.
void ReluBackward(float* dx, const float* dy, const float* y, int64_t n);
// y = tanh(x) within 1e-6 (a vectorised approximation); y may alias x.
void TanhForward(float* y, const float* x, int64_t n);
// dx = dy * (1 - y^2); dx may alias dy.
void TanhBackward(float* dx, const float* dy, const float* y, int64_t n);

}  // namespace bsac::kernels
