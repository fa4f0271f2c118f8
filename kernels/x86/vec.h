// The vector layer of the copy being compiled, for code written once over vectors
// (fma_peak.cc, the column-major batch-1 product of dense.cc): Vec, kLanes, Broadcast, Load,
// Store, Zero, Fma, Add, HorizontalSum, kVectorNameValue, kAccumulators. The copy's -march
// (kernels/CMakeLists.txt) decides; this is the one place outside the homes that tells the sets
// apart.
#pragma once

#if defined(__AVX512F__)
#include "kernels/x86/avx512.h"
namespace bsac::kernels { namespace vec = avx512; }
#elif defined(__AVX2__) && defined(__FMA__)
#include "kernels/x86/avx2.h"
namespace bsac::kernels { namespace vec = avx2; }
#else
#include "kernels/x86/generic.h"
namespace bsac::kernels { namespace vec = generic; }
#endif
