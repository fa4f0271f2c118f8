// AVX-512 (x86-64-v4): the vector layer that code written once over vectors uses
// (kernels/x86/vec.h: the FMA peak, the tanh-Gaussian sampling). Internal: only the avx512 copy
// of the kernels includes it.
#pragma once

#include <immintrin.h>

// glibc's vector math library (libmvec), AVX-512 variants of expf, expm1f and logf (within 4 ulp).
extern "C" {
__m512 _ZGVeN16v_expf(__m512);
__m512 _ZGVeN16v_expm1f(__m512);
__m512 _ZGVeN16v_logf(__m512);
}

namespace bsac::kernels::avx512 {

// FMA peak: kAccumulators independent vector FMA chains, register-only, at full vector width.
using Vec = __m512;
constexpr int kLanes = 16;
inline Vec Broadcast(float v) { return _mm512_set1_ps(v); }
inline Vec Load(const float* p) { return _mm512_loadu_ps(p); }
inline Vec Fma(Vec a, Vec b, Vec c) { return _mm512_fmadd_ps(a, b, c); }
inline Vec Add(Vec a, Vec b) { return _mm512_add_ps(a, b); }
inline void Store(float* p, Vec v) { _mm512_storeu_ps(p, v); }
inline float HorizontalSum(Vec v) {
  alignas(64) float lanes[16];
  _mm512_store_ps(lanes, v);
  float s = 0.0f;
  for (float x : lanes) s += x;
  return s;
}
constexpr const char* kVectorNameValue = "AVX-512";

// Element-wise work (the tanh-Gaussian sampling, kernels/x86/tanh_gaussian_simd.h). Max and Min
// are zero-masked: the unmasked intrinsics trip GCC 12's -Wmaybe-uninitialized.
using Mask = __mmask16;
// Lanes [0, rest) of 16 (none for rest <= 0).
inline Mask TailMask(int rest) {
  if (rest <= 0) return 0;
  return rest >= 16 ? static_cast<Mask>(0xFFFF) : static_cast<Mask>((1u << rest) - 1);
}
inline Vec MaskLoad(Mask m, const float* p) { return _mm512_maskz_loadu_ps(m, p); }
inline void MaskStore(float* p, Mask m, Vec v) { _mm512_mask_storeu_ps(p, m, v); }
inline Vec Zero() { return _mm512_setzero_ps(); }
inline Vec Sub(Vec a, Vec b) { return _mm512_sub_ps(a, b); }
inline Vec Mul(Vec a, Vec b) { return _mm512_mul_ps(a, b); }
inline Vec Div(Vec a, Vec b) { return _mm512_div_ps(a, b); }
inline Vec Max(Vec a, Vec b) { return _mm512_maskz_max_ps(0xFFFF, a, b); }
inline Vec Min(Vec a, Vec b) { return _mm512_maskz_min_ps(0xFFFF, a, b); }
inline Vec And(Vec a, Vec b) { return _mm512_and_ps(a, b); }
inline Vec AndNot(Vec a, Vec b) { return _mm512_andnot_ps(a, b); }  // ~a & b
inline Vec Or(Vec a, Vec b) { return _mm512_or_ps(a, b); }
inline Vec Exp(Vec v) { return _ZGVeN16v_expf(v); }
inline Vec Expm1(Vec v) { return _ZGVeN16v_expm1f(v); }
inline Vec Log(Vec v) { return _ZGVeN16v_logf(v); }
// Two FMA pipes x 4-cycle latency need 8 chains; 16 leaves slack and fits the 32 registers.
constexpr int kAccumulators = 16;

}  // namespace bsac::kernels::avx512
