// Regression losses with their gradients, and Polyak averaging of target networks.
// Sums are accumulated in double, so that a loss over 4096 samples keeps 1e-6 relative accuracy.
#pragma once

#include <cstdint>

namespace bsac::kernels {

// One part (a shard) of a mean squared error over a batch: returns sum + sum_i (pred[i] -
// target[i])^2 over its n values, and with grad not null sets grad[i] = 2 (pred[i] - target[i])
// inv_batch, the gradient of the whole batch's mean (inv_batch = 1 / batch size).
double SquaredErrorSum(float* grad, const float* pred, const float* target, int64_t n,
                       float inv_batch, double sum = 0.0);

// mean((pred - target)^2) over n values (PyTorch's F.mse_loss), with grad (if not null) its
// gradient 2 (pred[i] - target[i]) / n: SquaredErrorSum over the whole batch.
double MseLoss(float* grad, const float* pred, const float* target, int64_t n);

// target = (1 - tau) target + tau source, element-wise over n values.
void PolyakUpdate(float* target, const float* source, int64_t n, float tau);

// sum of v[i]^2 in double.
double SquaredNorm(const float* v, int64_t n);

}  // namespace bsac::kernels
