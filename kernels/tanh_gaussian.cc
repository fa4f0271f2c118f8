#include "kernels/tanh_gaussian.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#if defined(__AVX512F__)
#include <immintrin.h>

// glibc's vector math library (libmvec), AVX-512 variants of expf, expm1f and logf.
extern "C" {
__m512 _ZGVeN16v_expf(__m512);
__m512 _ZGVeN16v_expm1f(__m512);
__m512 _ZGVeN16v_logf(__m512);
}
#elif defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>

#include "kernels/avx2_util.h"

// libmvec's AVX2 variants of expf, expm1f and logf.
extern "C" {
__m256 _ZGVdN8v_expf(__m256);
__m256 _ZGVdN8v_expm1f(__m256);
__m256 _ZGVdN8v_logf(__m256);
}
#define BSAC_TANH_GAUSSIAN_AVX2 1
#endif

namespace bsac::kernels {
namespace {

constexpr double kHalfLog2Pi = 0.91893853320467274178;  // log(2 pi) / 2
constexpr double kLog2 = std::numbers::ln2;

template <typename T>
T Softplus(T x) {
  return std::max(x, T{0}) + std::log1p(std::exp(-std::abs(x)));
}

// log(1 - tanh(u)^2), stable for any u.
template <typename T>
T LogOneMinusTanhSquared(T u) {
  return T{2} * (static_cast<T>(kLog2) - u - Softplus(T{-2} * u));
}

#if defined(__AVX512F__)
// 16 samples of one dimension with noise (lanes under `mask`), three transcendentals from
// glibc's vector math library (libmvec, within 4 ulp): s = exp(l), em = expm1(-2|u|),
// log(2 + em). With em, tanh(u) = sign(u) (-em) / (2 + em) (no cancellation near 0) and softplus(-2u) =
// max(-2u, 0) + log(2 + em), the stable correction above with one exponential for both.
void TanhGaussian16(float* action, float* pre_tanh, float* log_prob, const float* mean,
                    const float* log_std, const float* noise, __mmask16 mask,
                    LogStdBounds bounds) {
  // (Zero-masked max/min: the unmasked intrinsics trip GCC 12's -Wmaybe-uninitialized.)
  const __mmask16 all = 0xFFFF;
  const __m512 l =
      _mm512_maskz_min_ps(all,
                          _mm512_maskz_max_ps(all, _mm512_maskz_loadu_ps(mask, log_std),
                                              _mm512_set1_ps(bounds.min)),
                          _mm512_set1_ps(bounds.max));
  const __m512 e = _mm512_maskz_loadu_ps(mask, noise);
  const __m512 u = _mm512_fmadd_ps(_ZGVeN16v_expf(l), e, _mm512_maskz_loadu_ps(mask, mean));
  _mm512_mask_storeu_ps(pre_tanh, mask, u);
  const __m512 sign = _mm512_set1_ps(-0.0f), two = _mm512_set1_ps(2.0f);
  const __m512 abs_u = _mm512_andnot_ps(sign, u);
  const __m512 em = _ZGVeN16v_expm1f(_mm512_mul_ps(_mm512_set1_ps(-2.0f), abs_u));
  const __m512 den = _mm512_add_ps(two, em);
  const __m512 th = _mm512_div_ps(_mm512_sub_ps(_mm512_setzero_ps(), em), den);
  _mm512_mask_storeu_ps(action, mask, _mm512_or_ps(th, _mm512_and_ps(sign, u)));
  if (log_prob == nullptr) return;
  const __m512 minus_2u = _mm512_mul_ps(_mm512_set1_ps(-2.0f), u);
  const __m512 softplus = _mm512_add_ps(_mm512_maskz_max_ps(all, minus_2u, _mm512_setzero_ps()),
                                        _ZGVeN16v_logf(den));
  // log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))
  const __m512 correction = _mm512_mul_ps(
      two, _mm512_sub_ps(_mm512_sub_ps(_mm512_set1_ps(static_cast<float>(kLog2)), u), softplus));
  // -e^2 / 2 - l - log(2 pi) / 2 - correction
  __m512 term = _mm512_mul_ps(_mm512_set1_ps(-0.5f), _mm512_mul_ps(e, e));
  term = _mm512_sub_ps(_mm512_sub_ps(term, l), _mm512_set1_ps(static_cast<float>(kHalfLog2Pi)));
  term = _mm512_sub_ps(term, correction);
  _mm512_mask_storeu_ps(log_prob, mask, _mm512_add_ps(_mm512_maskz_loadu_ps(mask, log_prob), term));
}
#elif defined(BSAC_TANH_GAUSSIAN_AVX2)
// The same for 8 samples (lanes under `mask`).
void TanhGaussian8(float* action, float* pre_tanh, float* log_prob, const float* mean,
                   const float* log_std, const float* noise, __m256i mask, LogStdBounds bounds) {
  const __m256 l = _mm256_min_ps(
      _mm256_max_ps(_mm256_maskload_ps(log_std, mask), _mm256_set1_ps(bounds.min)),
      _mm256_set1_ps(bounds.max));
  const __m256 e = _mm256_maskload_ps(noise, mask);
  const __m256 u = _mm256_fmadd_ps(_ZGVdN8v_expf(l), e, _mm256_maskload_ps(mean, mask));
  _mm256_maskstore_ps(pre_tanh, mask, u);
  const __m256 sign = _mm256_set1_ps(-0.0f), two = _mm256_set1_ps(2.0f);
  const __m256 abs_u = _mm256_andnot_ps(sign, u);
  const __m256 em = _ZGVdN8v_expm1f(_mm256_mul_ps(_mm256_set1_ps(-2.0f), abs_u));
  const __m256 den = _mm256_add_ps(two, em);
  const __m256 th = _mm256_div_ps(_mm256_sub_ps(_mm256_setzero_ps(), em), den);
  _mm256_maskstore_ps(action, mask, _mm256_or_ps(th, _mm256_and_ps(sign, u)));
  if (log_prob == nullptr) return;
  const __m256 minus_2u = _mm256_mul_ps(_mm256_set1_ps(-2.0f), u);
  const __m256 softplus =
      _mm256_add_ps(_mm256_max_ps(minus_2u, _mm256_setzero_ps()), _ZGVdN8v_logf(den));
  // log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))
  const __m256 correction = _mm256_mul_ps(
      two, _mm256_sub_ps(_mm256_sub_ps(_mm256_set1_ps(static_cast<float>(kLog2)), u), softplus));
  // -e^2 / 2 - l - log(2 pi) / 2 - correction
  __m256 term = _mm256_mul_ps(_mm256_set1_ps(-0.5f), _mm256_mul_ps(e, e));
  term = _mm256_sub_ps(_mm256_sub_ps(term, l), _mm256_set1_ps(static_cast<float>(kHalfLog2Pi)));
  term = _mm256_sub_ps(term, correction);
  _mm256_maskstore_ps(log_prob, mask, _mm256_add_ps(_mm256_maskload_ps(log_prob, mask), term));
}
#endif

}  // namespace

void TanhGaussianForward(float* action, float* pre_tanh, float* log_prob, const float* mean,
                         const float* log_std, const float* noise, int a, int batch,
                         LogStdBounds bounds) {
  if (log_prob != nullptr) std::fill(log_prob, log_prob + batch, 0.0f);
#if defined(__AVX512F__)
  // The sampling path (every update) in vectors; the deterministic one (acting, evaluation: a
  // few elements) stays on the scalar loop below, so that its action is std::tanh(mean) exactly.
  for (int d = 0; d < a && noise != nullptr; ++d) {
    const int64_t row = int64_t{d} * batch;
    for (int b = 0; b < batch; b += 16) {
      const int rest = batch - b;
      const __mmask16 mask =
          rest >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << rest) - 1);
      TanhGaussian16(action + row + b, pre_tanh + row + b,
                     log_prob == nullptr ? nullptr : log_prob + b, mean + row + b,
                     log_std + row + b, noise + row + b, mask, bounds);
    }
  }
  if (noise != nullptr) return;
#elif defined(BSAC_TANH_GAUSSIAN_AVX2)
  // As above, 8 samples at a time.
  for (int d = 0; d < a && noise != nullptr; ++d) {
    const int64_t row = int64_t{d} * batch;
    for (int b = 0; b < batch; b += 8) {
      TanhGaussian8(action + row + b, pre_tanh + row + b,
                    log_prob == nullptr ? nullptr : log_prob + b, mean + row + b,
                    log_std + row + b, noise + row + b, avx2::TailMask(batch - b), bounds);
    }
  }
  if (noise != nullptr) return;
#endif
  for (int d = 0; d < a; ++d) {
    const int row = d * batch;
    for (int b = 0; b < batch; ++b) {
      const int i = row + b;
      const float l = std::clamp(log_std[i], bounds.min, bounds.max);
      const float e = noise == nullptr ? 0.0f : noise[i];
      const float u = mean[i] + std::exp(l) * e;
      pre_tanh[i] = u;
      action[i] = std::tanh(u);
      if (log_prob != nullptr) {
        log_prob[b] += -0.5f * e * e - l - static_cast<float>(kHalfLog2Pi) -
                       LogOneMinusTanhSquared(u);
      }
    }
  }
}

void TanhGaussianBackward(float* dmean, float* dlog_std, const float* daction,
                          const float* dlog_prob, const float* action, const float* log_std,
                          const float* noise, int a, int batch, LogStdBounds bounds) {
  for (int d = 0; d < a; ++d) {
    const int row = d * batch;
    for (int b = 0; b < batch; ++b) {
      const int i = row + b;
      const float act = action[i];
      const float dlp = dlog_prob == nullptr ? 0.0f : dlog_prob[b];
      // d/du: through a = tanh(u) (da/du = 1 - a^2) and through -log(1 - tanh(u)^2) (= 2a).
      const float du = (daction == nullptr ? 0.0f : daction[i] * (1.0f - act * act)) +
                       dlp * 2.0f * act;
      dmean[i] = du;
      const float r = log_std[i];
      const bool inside = r >= bounds.min && r <= bounds.max;
      const float l = std::clamp(r, bounds.min, bounds.max);
      const float e = noise == nullptr ? 0.0f : noise[i];
      // u = m + exp(l) e, and log p has the term -l.
      dlog_std[i] = inside ? du * std::exp(l) * e - dlp : 0.0f;
    }
  }
}

void TanhGaussianForwardReference(double* action, double* log_prob, const double* mean,
                                  const double* log_std, const double* noise, int a, int batch,
                                  LogStdBounds bounds) {
  for (int b = 0; b < batch; ++b) log_prob[b] = 0.0;
  for (int d = 0; d < a; ++d) {
    for (int b = 0; b < batch; ++b) {
      const int i = d * batch + b;
      const double l = std::clamp(log_std[i], double{bounds.min}, double{bounds.max});
      const double e = noise == nullptr ? 0.0 : noise[i];
      const double u = mean[i] + std::exp(l) * e;
      action[i] = std::tanh(u);
      log_prob[b] += -0.5 * e * e - l - kHalfLog2Pi - LogOneMinusTanhSquared(u);
    }
  }
}

}  // namespace bsac::kernels
