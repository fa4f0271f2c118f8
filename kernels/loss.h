// Regression losses with their gradients, and Polyak averaging of target networks.
// Sums are accumulated in double, so that a loss over 4096 samples keeps 1e-6 relative accuracy.
#pragma once

#include <cstdint>

namespace bsac::kernels {

// mean((pred - target)^2) over n values (PyTorch's F.mse_loss). If grad is not null,
// grad[i] = scale * d loss / d pred[i] = scale * 2 (pred[i] - target[i]) / n.
double MseLoss(float* grad, const float* pred, const float* target, int64_t n, float scale = 1.0f);

// mean(huber_delta(pred - target)), huber(x) = x^2 / 2 for |x| <= delta, else
// delta (|x| - delta / 2) (PyTorch's F.huber_loss). grad as for MseLoss.
double HuberLoss(float* grad, const float* pred, const float* target, int64_t n, float delta,
                 float scale = 1.0f);

// target = (1 - tau) target + tau source, element-wise over n values.
void PolyakUpdate(float* target, const float* source, int64_t n, float tau);

// sum of v[i]^2 in double.
double SquaredNorm(const float* v, int64_t n);

}  // namespace bsac::kernels
