// Adam's elementwise step, compiled once per instruction set (kernels/isa_table.h) and without
// floating-point contraction (CMake: -ffp-contract=off for this file): the products and sums
// stay separate roundings, as in PyTorch's single-tensor Adam, so the step is the same on every
// instruction set; the copies differ only in vector width.
#include <cmath>

#include "kernels/adam.h"

namespace bsac::kernels {

void AdamUpdate(float* __restrict params, const float* __restrict grad, float* __restrict m,
                float* __restrict v, int64_t n, const kernel_types::AdamCoefficients& coefficients) {
  const kernel_types::AdamCoefficients c = coefficients;
  for (int64_t i = 0; i < n; ++i) {
    const float g = grad[i];
    m[i] = c.b1 * m[i] + c.one_minus_b1 * g;
    v[i] = c.b2 * v[i] + c.one_minus_b2 * g * g;
    params[i] -= c.step_size * m[i] / (std::sqrt(v[i]) / c.bias2_sqrt + c.eps);
  }
}

}  // namespace bsac::kernels
