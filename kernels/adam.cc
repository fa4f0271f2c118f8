#include "kernels/adam.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kernels/loss.h"

namespace bsac::kernels {
namespace {

// Elements [begin, end) of one step.
void AdamRange(float* params, const float* grad, float* m, float* v, int64_t begin, int64_t end,
               const kernel_types::AdamCoefficients& c) {
  AdamUpdate(params + begin, grad + begin, m + begin, v + begin, end - begin, c);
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
  const Coefficients c = NextCoefficients();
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

Adam::Coefficients Adam::NextCoefficients() {
  ++step_;
  // Each coefficient is computed in double and rounded to float once, as PyTorch does with
  // its Python-float scalars.
  const double bias1 = 1.0 - std::pow(config_.beta1, static_cast<double>(step_));
  const double bias2 = 1.0 - std::pow(config_.beta2, static_cast<double>(step_));
  return Coefficients{static_cast<float>(config_.beta1),
                      static_cast<float>(1.0 - config_.beta1),
                      static_cast<float>(config_.beta2),
                      static_cast<float>(1.0 - config_.beta2),
                      static_cast<float>(config_.lr / bias1),
                      static_cast<float>(std::sqrt(bias2)),
                      static_cast<float>(config_.eps)};
}

double Adam::StepSum(float* params, float* grad, float* const* parts, int num_parts,
                     float* target, float tau, const RangeRunner& run, bool clear_parts) {
  const int64_t n = size();
  // out[0, end - begin) = the parts' sum over [begin, end).
  const auto sum_into = [=](float* out_begin, int64_t begin, int64_t end) {
    for (int p = 0; p < num_parts; ++p) {
      float* __restrict part = parts[p] + begin;
      float* __restrict out = out_begin;
      const int64_t len = end - begin;
      if (clear_parts) {
        for (int64_t i = 0; i < len; ++i) {
          out[i] = p == 0 ? part[i] : out[i] + part[i];
          part[i] = 0.0f;
        }
      } else {
        for (int64_t i = 0; i < len; ++i) out[i] = p == 0 ? part[i] : out[i] + part[i];
      }
    }
  };
  const auto sum = [=](int64_t begin, int64_t end) { sum_into(grad + begin, begin, end); };
  const auto whole = [&](const std::function<void(int64_t, int64_t)>& fn) {
    if (run) {
      run(n, fn);
    } else {
      fn(0, n);
    }
  };
  if (config_.max_grad_norm > 0.0) {
    if (grad == nullptr) {
      throw std::invalid_argument("Adam::StepSum: clipping needs a gradient buffer");
    }
    whole(sum);
    const double norm = Step(params, grad, run);
    if (target != nullptr) {
      whole([=](int64_t begin, int64_t end) {
        PolyakUpdate(target + begin, params + begin, end - begin, tau);
      });
    }
    return norm;
  }
  const Coefficients c = NextCoefficients();
  float* m = m_.data();
  float* v = v_.data();
  // Blocks of 2048 elements (8 KB per array): the block's gradient sum is still in L1 when the
  // step reads it, and the new parameters when the targets read them.
  constexpr int64_t kBlock = 2048;
  whole([=](int64_t begin, int64_t end) {
    for (int64_t b0 = begin; b0 < end; b0 += kBlock) {
      const int64_t b1 = std::min(end, b0 + kBlock);
      if (grad != nullptr) {
        sum(b0, b1);
        AdamRange(params, grad, m, v, b0, b1, c);
      } else {
        // The block's sum never leaves L1: one array fewer to write back per step.
        alignas(64) float block[kBlock];
        sum_into(block, b0, b1);
        AdamUpdate(params + b0, block, m + b0, v + b0, b1 - b0, c);
      }
      if (target != nullptr) PolyakUpdate(target + b0, params + b0, b1 - b0, tau);
    }
  });
  return 0.0;
}

}  // namespace bsac::kernels
