// The types of the kernels' interface, in a namespace of their own: every instruction set's
// copy of the kernels (kernels/isa.h) names the same types, so that one dispatch table serves
// all of them.
#pragma once

#include <cstdint>

namespace bsac::kernel_types {

enum class Trans : uint8_t { kNo, kYes };

// The clamp of the raw log-std of the tanh-Gaussian head.
struct LogStdBounds {
  float min = -20.0f;
  float max = 2.0f;
};

}  // namespace bsac::kernel_types
