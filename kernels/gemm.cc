#include "kernels/gemm.h"

#include <cblas.h>
#include <libxsmm.h>

#if defined(__AVX512F__)
#include <immintrin.h>
#elif defined(__AVX2__) && defined(__FMA__)
#include "kernels/avx2_util.h"
#define BSAC_AVX2_GEMV 1
#endif

#include <algorithm>
#include <cmath>
#include <mutex>
#include <utility>

namespace bsac::kernels {
namespace {

void EnsureSingleThreaded() {
  static std::once_flag once;
  std::call_once(once, [] {
    openblas_set_num_threads(1);
    libxsmm_init();
  });
}

// The products of one update shard (batch n = 16-256: the layers' forward C = A B and input
// gradient C = A^T B) through LIBXSMM's JIT kernels, which work on the operands in place: at
// these sizes packing them costs OpenBLAS a large part of the product (measured:
// docs/bench-log/). Above 256 OpenBLAS's cache blocking wins. Row-major C = op(A) B is
// column-major C^T = B^T op(A)^T, so LIBXSMM gets (M, N, K) = (n, m, k) with B first;
// op(A) = A^T becomes its transposed second operand. Weight gradients (B^T) stay with OpenBLAS:
// LIBXSMM 1.17 has no JIT kernel with a transposed first operand. False when LIBXSMM has no
// kernel for the case.
constexpr int kXsmmMinBatch = 16, kXsmmMaxBatch = 256;
bool XsmmGemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a,
              int lda, const float* b, int ldb, float beta, float* c, int ldc) {
  if (trans_b != Trans::kNo || n < kXsmmMinBatch || n > kXsmmMaxBatch || alpha != 1.0f ||
      (beta != 0.0f && beta != 1.0f)) {
    return false;
  }
#if !defined(__AVX512F__)
  // On AVX2 LIBXSMM's kernels lead only for thin products (n <= 32, or m or k small): OpenBLAS
  // takes those with m, k >= 64 above 32 samples (measured: docs/bench-log/).
  if (n > 32 && m >= 64 && k >= 64) return false;
#endif
  const int flags = trans_a == Trans::kYes ? LIBXSMM_GEMM_FLAG_TRANS_B : LIBXSMM_GEMM_FLAG_NONE;
  const int prefetch = LIBXSMM_PREFETCH_NONE;
  const libxsmm_blasint lda_x = ldb, ldb_x = lda, ldc_x = ldc;
  const libxsmm_smmfunction kernel =
      libxsmm_smmdispatch(n, m, k, &lda_x, &ldb_x, &ldc_x, &alpha, &beta, &flags, &prefetch);
  if (kernel == nullptr) return false;
  kernel(b, a, c);
  return true;
}

CBLAS_TRANSPOSE ToCblas(Trans t) { return t == Trans::kYes ? CblasTrans : CblasNoTrans; }

#if defined(__AVX512F__)
// Lanes 0-7 plus lanes 8-15. (Vector shuffles, not the cast/extract intrinsics: GCC 12 warns on
// their undefined operand.)
__m256 HalfSum(__m512 v) {
  const __m256 lo = __builtin_shufflevector(v, v, 0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 hi = __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15);
  return _mm256_add_ps(lo, hi);
}

float Sum(__m512 v) {
  const __m256 h = HalfSum(v);
  const __m128 q = _mm_add_ps(_mm256_castps256_ps128(h), _mm256_extractf128_ps(h, 1));
  const __m128 d = _mm_hadd_ps(q, q);
  return _mm_cvtss_f32(_mm_hadd_ps(d, d));
}

// Long rows with x held in registers: the first NV <= ceil(k / 16) <= 24 vectors of x loaded
// once, so the row loop issues one load per FMA (the weights) instead of two. The sums are those
// of the general loop below, in its order: within the whole 64-float blocks vector v goes to
// chain v % 4, the remaining whole vectors to chain 0, the masked tail to chain 1. Vectors from
// NV on must be zero in x: they would add exact zeros (chains start at +0, and +0 + -0 = +0), so
// their weights are not read.
template <int NV, class Store>
void GemvRowsXInRegisters(int m, int k, const float* a, int lda, const float* x,
                          const Store& store) {
  const int full = k / 16, blocked = k / 64 * 4;
  const __mmask16 tail = static_cast<__mmask16>((1u << (k - 16 * full)) - 1u);
  __m512 xv[NV];
  #pragma GCC unroll 24
  for (int v = 0; v < NV; ++v) {
    xv[v] = v < full ? _mm512_loadu_ps(x + 16 * v) : _mm512_maskz_loadu_ps(tail, x + 16 * v);
    __asm__("" : "+v"(xv[v]));  // kept in registers for all rows
  }
  for (int i = 0; i < m; ++i) {
    const float* r = a + static_cast<ptrdiff_t>(i) * lda;
    __m512 c[4] = {_mm512_setzero_ps(), _mm512_setzero_ps(), _mm512_setzero_ps(),
                   _mm512_setzero_ps()};
    #pragma GCC unroll 24
    for (int v = 0; v < NV; ++v) {
      if (v < blocked) {
        c[v % 4] = _mm512_fmadd_ps(_mm512_loadu_ps(r + 16 * v), xv[v], c[v % 4]);
      } else if (v < full) {
        c[0] = _mm512_fmadd_ps(_mm512_loadu_ps(r + 16 * v), xv[v], c[0]);
      } else {
        c[1] = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(tail, r + 16 * v), xv[v], c[1]);
      }
    }
    store(i, Sum(_mm512_add_ps(_mm512_add_ps(c[0], c[1]), _mm512_add_ps(c[2], c[3]))));
  }
}

// k <= 16 * 24 = 384: 24 vectors of x, 4 chains and the row's vector fit the 32 registers.
constexpr int kMaxXVectors = 24;

template <class Store, int... NV>
void XInRegistersTable(int m, int k, int nv, const float* a, int lda, const float* x,
                       const Store& store, std::integer_sequence<int, NV...>) {
  // One call of the instance for nv vectors (NV + 1 = nv).
  ((NV + 1 == nv ? (GemvRowsXInRegisters<NV + 1>(m, k, a, lda, x, store), 0) : 0), ...);
}

// The number of vectors of x[k] up to its last non-zero one (0 if x is all zero).
int UsedVectors(int k, const float* x) {
  int nv = (k + 15) / 16;
  if (nv * 16 > k) {
    const __mmask16 tail = static_cast<__mmask16>((1u << (k - 16 * (nv - 1))) - 1u);
    if (_mm512_mask_cmpneq_ps_mask(tail, _mm512_maskz_loadu_ps(tail, x + 16 * (nv - 1)),
                                   _mm512_setzero_ps()) != 0) {
      return nv;
    }
    --nv;
  }
  while (nv > 0 && _mm512_cmpneq_ps_mask(_mm512_loadu_ps(x + 16 * (nv - 1)),
                                         _mm512_setzero_ps()) == 0) {
    --nv;
  }
  return nv;
}

// Trailing zero vectors of x are skipped: Humanoid-v2/v3 observations end in 84 zeros
// (cfrc_ext, never filled under MuJoCo 2.x), a fifth of the state projection's weights at batch
// 1. The sums are unchanged bit for bit, for finite weights (an infinite weight times zero would
// have given NaN).
template <class Store>
void XInRegisters(int m, int k, const float* a, int lda, const float* x, const Store& store) {
  const int nv = UsedVectors(k, x);
  if (nv == 0) {
    for (int i = 0; i < m; ++i) store(i, 0.0f);
    return;
  }
  XInRegistersTable(m, k, nv, a, lda, x, store, std::make_integer_sequence<int, kMaxXVectors>());
}

// The batch-1 product: y[i * incy] = alpha * (A[m x k] x)[i] + beta * y[i * incy], A row-major
// with leading dimension lda, x contiguous; k in steps of 16 with a masked tail. Faster than
// cblas_sgemv at the networks' sizes (measured: docs/bench-log/).
void GemvRowsAvx512(int m, int k, float alpha, const float* a, int lda, const float* x, float beta,
                    float* y, int incy) {
  const int k16 = k & ~15;
  const __mmask16 tail = static_cast<__mmask16>((1u << (k - k16)) - 1u);
  auto store = [&](int i, float dot) {
    float& out = y[static_cast<ptrdiff_t>(i) * incy];
    out = beta == 0.0f ? alpha * dot : alpha * dot + beta * out;
  };
  if (k >= 64 && k <= 16 * kMaxXVectors) {
    // x in registers: one load per FMA instead of two (measured: docs/bench-log/).
    XInRegisters(m, k, a, lda, x, store);
    return;
  }
  if (k >= 64) {
    // Longer rows: one row at a time, 4 chains along it. A single sequential stream is what the
    // prefetchers serve best: blocks of 2, 4 or 8 rows sharing the x loads are slower (measured:
    // docs/bench-log/).
    for (int i = 0; i < m; ++i) {
      const float* r = a + static_cast<ptrdiff_t>(i) * lda;
      __m512 c0 = _mm512_setzero_ps(), c1 = c0, c2 = c0, c3 = c0;
      int j = 0;
      for (; j + 64 <= k; j += 64) {
        c0 = _mm512_fmadd_ps(_mm512_loadu_ps(r + j), _mm512_loadu_ps(x + j), c0);
        c1 = _mm512_fmadd_ps(_mm512_loadu_ps(r + j + 16), _mm512_loadu_ps(x + j + 16), c1);
        c2 = _mm512_fmadd_ps(_mm512_loadu_ps(r + j + 32), _mm512_loadu_ps(x + j + 32), c2);
        c3 = _mm512_fmadd_ps(_mm512_loadu_ps(r + j + 48), _mm512_loadu_ps(x + j + 48), c3);
      }
      for (; j + 16 <= k; j += 16) {
        c0 = _mm512_fmadd_ps(_mm512_loadu_ps(r + j), _mm512_loadu_ps(x + j), c0);
      }
      if (tail != 0) {
        c1 = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(tail, r + k16),
                             _mm512_maskz_loadu_ps(tail, x + k16), c1);
      }
      store(i, Sum(_mm512_add_ps(_mm512_add_ps(c0, c1), _mm512_add_ps(c2, c3))));
    }
    return;
  }
  // Short rows (the state projection's O = 11, 17; parent actions): 8 rows at a time, so that
  // one reduction tree serves 8 rows.
  int i = 0;
  for (; i + 8 <= m; i += 8) {
    const float* r = a + static_cast<ptrdiff_t>(i) * lda;
    __m512 acc[8];
    for (int q = 0; q < 8; ++q) acc[q] = _mm512_setzero_ps();
    for (int j = 0; j < k16; j += 16) {
      __m512 xv = _mm512_loadu_ps(x + j);
      // One load for the 8 rows: GCC would fold it into each row's FMA, doubling the loads.
      __asm__("" : "+v"(xv));
      for (int q = 0; q < 8; ++q) {
        acc[q] =
            _mm512_fmadd_ps(_mm512_loadu_ps(r + static_cast<ptrdiff_t>(q) * lda + j), xv, acc[q]);
      }
    }
    if (tail != 0) {
      const __m512 xv = _mm512_maskz_loadu_ps(tail, x + k16);
      for (int q = 0; q < 8; ++q) {
        acc[q] = _mm512_fmadd_ps(
            _mm512_maskz_loadu_ps(tail, r + static_cast<ptrdiff_t>(q) * lda + k16), xv, acc[q]);
      }
    }
    // Reduce the 8 accumulators to 8 sums: halve to 256 bits, then a hadd tree.
    __m256 h[8];
    for (int q = 0; q < 8; ++q) h[q] = HalfSum(acc[q]);
    const __m256 h0123 = _mm256_hadd_ps(_mm256_hadd_ps(h[0], h[1]), _mm256_hadd_ps(h[2], h[3]));
    const __m256 h4567 = _mm256_hadd_ps(_mm256_hadd_ps(h[4], h[5]), _mm256_hadd_ps(h[6], h[7]));
    const __m256 sums = _mm256_add_ps(_mm256_permute2f128_ps(h0123, h4567, 0x20),
                                      _mm256_permute2f128_ps(h0123, h4567, 0x31));
    if (incy == 1 && beta != 0.0f) {
      _mm256_storeu_ps(
          y + i, _mm256_fmadd_ps(_mm256_set1_ps(alpha), sums,
                                 _mm256_mul_ps(_mm256_set1_ps(beta), _mm256_loadu_ps(y + i))));
    } else {
      alignas(32) float lanes[8];
      _mm256_store_ps(lanes, sums);
      for (int q = 0; q < 8; ++q) store(i + q, lanes[q]);
    }
  }
  for (; i < m; ++i) {
    const float* r = a + static_cast<ptrdiff_t>(i) * lda;
    __m512 acc = _mm512_setzero_ps();
    for (int j = 0; j < k16; j += 16) {
      acc = _mm512_fmadd_ps(_mm512_loadu_ps(r + j), _mm512_loadu_ps(x + j), acc);
    }
    if (tail != 0) {
      acc = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(tail, r + k16),
                            _mm512_maskz_loadu_ps(tail, x + k16), acc);
    }
    store(i, Sum(acc));
  }
}
#elif defined(BSAC_AVX2_GEMV)
// Rows [i, i + R) of the batch-1 product over columns [0, k): row q's vectors at 16t go to
// chain 0, at 16t + 8 to chain 1, a last whole vector to chain 0 and the masked tail to chain 1.
// (Always inlined: a call per 4 rows slows the whole product down; measured: docs/bench-log/.)
template <int R, class Store>
__attribute__((always_inline)) inline void GemvLongRowsAvx2(int i, int k, const float* a,
                                                            int lda, const float* x,
                                                            const Store& store) {
  const float* r[R];
  for (int q = 0; q < R; ++q) r[q] = a + static_cast<ptrdiff_t>(i + q) * lda;
  __m256 c[R][2];
  for (int q = 0; q < R; ++q) c[q][0] = c[q][1] = _mm256_setzero_ps();
  int j = 0;
  for (; j + 16 <= k; j += 16) {
    __m256 x0 = _mm256_loadu_ps(x + j), x1 = _mm256_loadu_ps(x + j + 8);
    if constexpr (R > 1) __asm__("" : "+x"(x0), "+x"(x1));  // one load for the R rows
    for (int q = 0; q < R; ++q) {
      c[q][0] = _mm256_fmadd_ps(_mm256_loadu_ps(r[q] + j), x0, c[q][0]);
      c[q][1] = _mm256_fmadd_ps(_mm256_loadu_ps(r[q] + j + 8), x1, c[q][1]);
    }
  }
  if (j + 8 <= k) {
    __m256 x0 = _mm256_loadu_ps(x + j);
    if constexpr (R > 1) __asm__("" : "+x"(x0));
    for (int q = 0; q < R; ++q) c[q][0] = _mm256_fmadd_ps(_mm256_loadu_ps(r[q] + j), x0, c[q][0]);
    j += 8;
  }
  if (j < k) {
    const __m256i tail = avx2::TailMask(k - j);
    __m256 x0 = _mm256_maskload_ps(x + j, tail);
    if constexpr (R > 1) __asm__("" : "+x"(x0));
    for (int q = 0; q < R; ++q) {
      c[q][1] = _mm256_fmadd_ps(_mm256_maskload_ps(r[q] + j, tail), x0, c[q][1]);
    }
  }
  if constexpr (R == 1) {
    store(i, avx2::Sum(_mm256_add_ps(c[0][0], c[0][1])));
  } else {
    __m256 v[8];
    for (int q = 0; q < 8; ++q) v[q] = q < R ? _mm256_add_ps(c[q][0], c[q][1]) : _mm256_setzero_ps();
    alignas(32) float sums[8];
    _mm256_store_ps(sums, avx2::LaneSums(v));
    for (int q = 0; q < R; ++q) store(i + q, sums[q]);
  }
}

// Batch-1 rows of k <= 8 NV floats: x in NV registers, 8 rows at a time into one lane-sum tree
// (row i's sum: its vectors in order, then the 8 lanes by LaneSums); the rows left over after
// the last whole 8 go one at a time, lanes summed by avx2::Sum, whose order differs (so a row's
// bits depend on its place in the 8-row grid: see BatchOneRowsAreIndependent). Templated on NV
// so that the row loop unrolls: with a run-time count the loop's overhead outweighs the few
// FMAs of a short row.
template <int NV>
void GemvShortRowsAvx2(int m, int k, float alpha, const float* a, int lda, const float* x,
                       float beta, float* y, int incy) {
  __m256 xv[NV];
  const __m256i last = avx2::TailMask(k - 8 * (NV - 1));
  for (int v = 0; v < NV; ++v) {
    xv[v] = v + 1 < NV ? _mm256_loadu_ps(x + 8 * v) : _mm256_maskload_ps(x + 8 * v, last);
  }
  const auto row_dot = [&](const float* r) __attribute__((always_inline)) {
    __m256 acc = _mm256_mul_ps(NV == 1 ? _mm256_maskload_ps(r, last) : _mm256_loadu_ps(r), xv[0]);
    for (int v = 1; v < NV; ++v) {
      const __m256 w =
          v + 1 < NV ? _mm256_loadu_ps(r + 8 * v) : _mm256_maskload_ps(r + 8 * v, last);
      acc = _mm256_fmadd_ps(w, xv[v], acc);
    }
    return acc;
  };
  const __m256 va = _mm256_set1_ps(alpha), vb = _mm256_set1_ps(beta);
  int i = 0;
  for (; i + 8 <= m; i += 8) {
    __m256 acc[8];
    for (int q = 0; q < 8; ++q) acc[q] = row_dot(a + static_cast<ptrdiff_t>(i + q) * lda);
    __m256 sums = _mm256_mul_ps(va, avx2::LaneSums(acc));
    if (incy == 1) {
      if (beta != 0.0f) sums = _mm256_fmadd_ps(vb, _mm256_loadu_ps(y + i), sums);
      _mm256_storeu_ps(y + i, sums);
    } else {
      alignas(32) float lanes[8];
      _mm256_store_ps(lanes, sums);
      for (int q = 0; q < 8; ++q) {
        float& out = y[static_cast<ptrdiff_t>(i + q) * incy];
        out = beta == 0.0f ? lanes[q] : std::fma(beta, out, lanes[q]);
      }
    }
  }
  for (; i < m; ++i) {
    const float dot = alpha * avx2::Sum(row_dot(a + static_cast<ptrdiff_t>(i) * lda));
    float& out = y[static_cast<ptrdiff_t>(i) * incy];
    out = beta == 0.0f ? dot : std::fma(beta, out, dot);
  }
}

template <int... NV>
void ShortRowsTable(int m, int k, float alpha, const float* a, int lda, const float* x,
                    float beta, float* y, int incy, std::integer_sequence<int, NV...>) {
  const int nv = (k + 7) / 8;
  ((NV + 1 == nv ? (GemvShortRowsAvx2<NV + 1>(m, k, alpha, a, lda, x, beta, y, incy), 0) : 0),
   ...);
}

// The batch-1 product on AVX2 (16 registers of 8 floats): y[i * incy] = alpha * (A x)[i] +
// beta * y[i * incy] with x contiguous.
void GemvRowsAvx2(int m, int k, float alpha, const float* a, int lda, const float* x, float beta,
                  float* y, int incy) {
  auto store = [&](int i, float dot) {
    float& out = y[static_cast<ptrdiff_t>(i) * incy];
    out = beta == 0.0f ? alpha * dot : alpha * dot + beta * out;
  };
  if (k >= 32) {
    // Long rows: 4 rows at a time sharing the loads of x, 2 chains per row (10 loads per 8 FMAs,
    // where one row with 4 chains needs 2 loads per FMA and the loads set the pace).
    // Trailing x that is zero in whole blocks of 32 (Humanoid-v3's 84 zero contact forces) is
    // not read: the skipped terms are exact zeros and the chains and their order those of the
    // whole row, so the sums are the same bit for bit (finite weights).
    int used = k;
    while (used > 0 && x[used - 1] == 0.0f) --used;  // NaN != 0: counts as used
    const int kk = used == k ? k : std::min(k, (used + 31) / 32 * 32);
    int i = 0;
    for (; i + 4 <= m; i += 4) GemvLongRowsAvx2<4>(i, kk, a, lda, x, store);
    for (; i < m; ++i) GemvLongRowsAvx2<1>(i, kk, a, lda, x, store);
    return;
  }
  if (k == 0) {
    for (int i = 0; i < m; ++i) store(i, 0.0f);
    return;
  }
  if (k == 1) {
    // One column (a parent's single action): y = alpha a x0 + beta y, 8 rows per vector when
    // the column is contiguous (the lane-sum path below spends a vector on every row).
    const __m256 va = _mm256_set1_ps(alpha), vb = _mm256_set1_ps(beta), vx = _mm256_set1_ps(x[0]);
    int i = 0;
    if (lda == 1 && incy == 1) {
      for (; i + 8 <= m; i += 8) {
        __m256 v = _mm256_mul_ps(va, _mm256_mul_ps(_mm256_loadu_ps(a + i), vx));
        if (beta != 0.0f) v = _mm256_fmadd_ps(vb, _mm256_loadu_ps(y + i), v);
        _mm256_storeu_ps(y + i, v);
      }
    }
    for (; i < m; ++i) {
      const float dot = alpha * (a[static_cast<ptrdiff_t>(i) * lda] * x[0]);
      float& out = y[static_cast<ptrdiff_t>(i) * incy];
      out = beta == 0.0f ? dot : std::fma(beta, out, dot);
    }
    return;
  }
  // Short rows (the state projection's O = 11, 17; parent actions): x in registers.
  ShortRowsTable(m, k, alpha, a, lda, x, beta, y, incy, std::make_integer_sequence<int, 4>());
}
#endif

}  // namespace

void Gemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a,
          int lda, const float* b, int ldb, float beta, float* c, int ldc) {
  if (m == 0 || n == 0) return;
  EnsureSingleThreaded();
  if (n == 1) {
    // A matrix-vector product: SGEMV avoids SGEMM's packing overhead at batch 1.
#if defined(__AVX512F__)
    const int incx = trans_b == Trans::kNo ? ldb : 1;
    if (trans_a == Trans::kNo && incx == 1) {
      GemvRowsAvx512(m, k, alpha, a, lda, b, beta, c, ldc);
      return;
    }
#elif defined(BSAC_AVX2_GEMV)
    const int incx = trans_b == Trans::kNo ? ldb : 1;
    if (trans_a == Trans::kNo && incx == 1) {
      GemvRowsAvx2(m, k, alpha, a, lda, b, beta, c, ldc);
      return;
    }
#endif
    const int rows = trans_a == Trans::kNo ? m : k;
    const int cols = trans_a == Trans::kNo ? k : m;
    cblas_sgemv(CblasRowMajor, ToCblas(trans_a), rows, cols, alpha, a, lda, b,
                trans_b == Trans::kNo ? ldb : 1, beta, c, ldc);
    return;
  }
  if (XsmmGemm(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc)) return;
  cblas_sgemm(CblasRowMajor, ToCblas(trans_a), ToCblas(trans_b), m, n, k, alpha, a, lda, b, ldb,
              beta, c, ldc);
}

void GemmReference(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha,
                   const float* a, int lda, const float* b, int ldb, float beta, float* c,
                   int ldc) {
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) {
      double sum = 0.0;
      for (int p = 0; p < k; ++p) {
        const float av = trans_a == Trans::kNo ? a[i * lda + p] : a[p * lda + i];
        const float bv = trans_b == Trans::kNo ? b[p * ldb + j] : b[j * ldb + p];
        sum += double{av} * bv;
      }
      float& out = c[i * ldc + j];
      out = static_cast<float>(alpha * sum + (beta == 0.0f ? 0.0 : double{beta} * out));
    }
  }
}

bool BatchOneRowsAreIndependent() {
#if defined(__AVX512F__) || defined(BSAC_AVX2_GEMV)
  return true;
#else
  return false;
#endif
}

int BatchOneZeroGranule() {
#if defined(__AVX512F__)
  return 16;
#elif defined(BSAC_AVX2_GEMV)
  return 32;
#else
  return 0;
#endif
}

}  // namespace bsac::kernels
