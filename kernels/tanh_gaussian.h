// The tanh-squashed Gaussian policy head (SAC's), over a batch, forward and backward.
//
// Per action dimension, with mean m, raw log-std r, noise e ~ N(0, 1):
//   l = clamp(r, lo, hi),  s = exp(l),  u = m + s e  (reparameterised),  a = tanh(u)
//   log p(a) = -e^2 / 2 - l - log(2 pi) / 2 - log(1 - tanh(u)^2)
// with the tanh correction in the stable form log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)),
// finite for any u. The head's log-probability is the sum over its A dimensions.
// Layout is feature-major as in dense.h: [A x B] arrays, dimension d of sample b at d * B + b.
#pragma once

#include "kernels/types.h"

namespace bsac::kernels {

using kernel_types::LogStdBounds;

// action[A x B] = tanh(u), pre_tanh[A x B] = u, log_prob[B] = sum over dimensions.
// With noise == nullptr the head is deterministic: u = m, a = tanh(m), log_prob at e = 0.
// log_prob may be null.
void TanhGaussianForward(float* action, float* pre_tanh, float* log_prob, const float* mean,
                         const float* log_std, const float* noise, int a, int batch,
                         LogStdBounds bounds = {});

// Gradients to mean and raw log-std from upstream d action[A x B] and d log_prob[B] (either may
// be null: no gradient from that output). Uses the forward's action and the same noise.
// dmean and dlog_std are overwritten. The clamp passes gradient only inside [lo, hi].
void TanhGaussianBackward(float* dmean, float* dlog_std, const float* daction,
                          const float* dlog_prob, const float* action, const float* log_std,
                          const float* noise, int a, int batch, LogStdBounds bounds = {});

// Forward in double precision, plain loops: the reference for tests.
void TanhGaussianForwardReference(double* action, double* log_prob, const double* mean,
                                  const double* log_std, const double* noise, int a, int batch,
                                  LogStdBounds bounds = {});

}  // namespace bsac::kernels
