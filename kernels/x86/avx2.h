// AVX2 + FMA (x86-64-v3): helpers of the avx2 kernels and the vector layer that code written
// once over vectors uses (kernels/x86/vec.h: the FMA peak, the tanh-Gaussian sampling).
// Internal: only the avx2 copy of the kernels includes it.
#pragma once

#include <immintrin.h>

// libmvec's AVX2 variants of expf, expm1f and logf (within 4 ulp).
extern "C" {
__m256 _ZGVdN8v_expf(__m256);
__m256 _ZGVdN8v_expm1f(__m256);
__m256 _ZGVdN8v_logf(__m256);
}

namespace bsac::kernels::avx2 {

// Lanes [0, rest) set, for maskload and maskstore (none for rest <= 0, all for rest >= 8).
inline __m256i TailMask(int rest) {
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(rest), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
}

// The sum of the 8 lanes.
inline float Sum(__m256 v) {
  __m128 q = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  q = _mm_add_ps(q, _mm_movehl_ps(q, q));
  return _mm_cvtss_f32(_mm_add_ss(q, _mm_movehdup_ps(q)));
}

// Lane j of the result = the sum of the 8 lanes of v[j] (three rounds of hadd and a swap of
// halves).
inline __m256 LaneSums(const __m256 (&v)[8]) {
  const __m256 g0 = _mm256_hadd_ps(_mm256_hadd_ps(v[0], v[1]), _mm256_hadd_ps(v[2], v[3]));
  const __m256 g1 = _mm256_hadd_ps(_mm256_hadd_ps(v[4], v[5]), _mm256_hadd_ps(v[6], v[7]));
  return _mm256_add_ps(_mm256_permute2f128_ps(g0, g1, 0x20), _mm256_permute2f128_ps(g0, g1, 0x31));
}

// FMA peak: kAccumulators independent vector FMA chains, register-only, at full vector width.
using Vec = __m256;
constexpr int kLanes = 8;
inline Vec Broadcast(float v) { return _mm256_set1_ps(v); }
inline Vec Load(const float* p) { return _mm256_loadu_ps(p); }
inline Vec Fma(Vec a, Vec b, Vec c) { return _mm256_fmadd_ps(a, b, c); }
inline Vec Add(Vec a, Vec b) { return _mm256_add_ps(a, b); }
inline void Store(float* p, Vec v) { _mm256_storeu_ps(p, v); }
inline float HorizontalSum(Vec v) {
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, v);
  float s = 0.0f;
  for (float x : lanes) s += x;
  return s;
}
constexpr const char* kVectorNameValue = "AVX2";

// Element-wise work (the tanh-Gaussian sampling, kernels/x86/tanh_gaussian_simd.h).
using Mask = __m256i;  // TailMask above
inline Vec MaskLoad(Mask m, const float* p) { return _mm256_maskload_ps(p, m); }
inline void MaskStore(float* p, Mask m, Vec v) { _mm256_maskstore_ps(p, m, v); }
inline Vec Zero() { return _mm256_setzero_ps(); }
inline Vec Sub(Vec a, Vec b) { return _mm256_sub_ps(a, b); }
inline Vec Mul(Vec a, Vec b) { return _mm256_mul_ps(a, b); }
inline Vec Div(Vec a, Vec b) { return _mm256_div_ps(a, b); }
inline Vec Max(Vec a, Vec b) { return _mm256_max_ps(a, b); }
inline Vec Min(Vec a, Vec b) { return _mm256_min_ps(a, b); }
inline Vec And(Vec a, Vec b) { return _mm256_and_ps(a, b); }
inline Vec AndNot(Vec a, Vec b) { return _mm256_andnot_ps(a, b); }  // ~a & b
inline Vec Or(Vec a, Vec b) { return _mm256_or_ps(a, b); }
inline Vec Exp(Vec v) { return _ZGVdN8v_expf(v); }
inline Vec Expm1(Vec v) { return _ZGVdN8v_expm1f(v); }
inline Vec Log(Vec v) { return _ZGVdN8v_logf(v); }
// 16 registers only: 16 chains plus the two operands spill to the stack and measure far below
// the peak. 12 chains cover 2 pipes x 5-cycle latency.
constexpr int kAccumulators = 12;

}  // namespace bsac::kernels::avx2
