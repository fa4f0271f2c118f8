// The portable copy (x86-64 baseline, SSE2): the vector layer that code written once over
// vectors uses (kernels/x86/vec.h).
#pragma once

#include <emmintrin.h>

namespace bsac::kernels::generic {

// The portable build's floor (SSE2): a multiply and an add per lane, counted as the 2 flops of
// an FMA.
using Vec = __m128;
constexpr int kLanes = 4;
inline Vec Broadcast(float v) { return _mm_set1_ps(v); }
inline Vec Load(const float* p) { return _mm_loadu_ps(p); }
inline Vec Fma(Vec a, Vec b, Vec c) { return _mm_add_ps(_mm_mul_ps(a, b), c); }
inline Vec Add(Vec a, Vec b) { return _mm_add_ps(a, b); }
inline void Store(float* p, Vec v) { _mm_storeu_ps(p, v); }
inline Vec Zero() { return _mm_setzero_ps(); }
inline float HorizontalSum(Vec v) {
  alignas(16) float lanes[4];
  _mm_store_ps(lanes, v);
  return lanes[0] + lanes[1] + lanes[2] + lanes[3];
}
constexpr const char* kVectorNameValue = "SSE2 (no FMA)";
constexpr int kAccumulators = 12;

}  // namespace bsac::kernels::generic
