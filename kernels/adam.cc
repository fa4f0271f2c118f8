#include "kernels/adam.h"

#include <cmath>

#include "kernels/loss.h"

namespace bsac::kernels {
namespace {

struct Coefficients {
  float b1, one_minus_b1, b2, one_minus_b2, step_size, bias2_sqrt, eps;
};

// Elements [begin, end) of one step; restrict-qualified so that the loop vectorises.
void AdamRange(float* __restrict params, const float* __restrict grad, float* __restrict m,
               float* __restrict v, int64_t begin, int64_t end, const Coefficients c) {
  for (int64_t i = begin; i < end; ++i) {
    const float g = grad[i];
    m[i] = c.b1 * m[i] + c.one_minus_b1 * g;
    v[i] = c.b2 * v[i] + c.one_minus_b2 * g * g;
    params[i] -= c.step_size * m[i] / (std::sqrt(v[i]) / c.bias2_sqrt + c.eps);
  }
}

}  // namespace

Adam::Adam(int64_t size, AdamConfig config)
    : config_(config), m_(static_cast<size_t>(size), 0.0f), v_(static_cast<size_t>(size), 0.0f) {}

double Adam::Step(float* params, float* grad, const RangeRunner& run) {
  const int64_t n = size();
  double norm = 0.0;
  if (config_.max_grad_norm > 0.0) {
    norm = std::sqrt(SquaredNorm(grad, n));
    const double coef = config_.max_grad_norm / (norm + 1e-6);
    if (coef < 1.0) {
      const float c = static_cast<float>(coef);
      for (int64_t i = 0; i < n; ++i) grad[i] *= c;
    }
  }
  ++step_;
  // Each coefficient is computed in double and rounded to float once, as PyTorch does with
  // its Python-float scalars.
  const double bias1 = 1.0 - std::pow(config_.beta1, static_cast<double>(step_));
  const double bias2 = 1.0 - std::pow(config_.beta2, static_cast<double>(step_));
  const Coefficients c{static_cast<float>(config_.beta1),
                       static_cast<float>(1.0 - config_.beta1),
                       static_cast<float>(config_.beta2),
                       static_cast<float>(1.0 - config_.beta2),
                       static_cast<float>(config_.lr / bias1),
                       static_cast<float>(std::sqrt(bias2)),
                       static_cast<float>(config_.eps)};
  float* m = m_.data();
  float* v = v_.data();
  const auto update = [=](int64_t begin, int64_t end) { AdamRange(params, grad, m, v, begin, end, c); };
  if (run) {
    run(n, update);
  } else {
    update(0, n);
  }
  return norm;
}

}  // namespace bsac::kernels
