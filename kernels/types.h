// The types of the kernels' interface, in a namespace of their own: every instruction set's
// copy of the kernels (kernels/isa.h) names the same types, so that one dispatch table serves
// all of them.
#pragma once

#include <cstdint>

namespace bsac::kernel_types {

enum class Trans : uint8_t { kNo, kYes };

// One Adam step's coefficients (kernels/adam.h), each rounded to float once.
struct AdamCoefficients {
  float b1, one_minus_b1, b2, one_minus_b2, step_size, bias2_sqrt, eps;
};

// The clamp of the raw log-std of the tanh-Gaussian head.
struct LogStdBounds {
  float min = -20.0f;
  float max = 2.0f;
};

}  // namespace bsac::kernel_types
