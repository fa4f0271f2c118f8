// The AVX-512 kernels (x86-64-v4; kernels/x86/simd.h): the small-input register kernels of
// dense layers, row sums, the batch-1 product and the tanh-Gaussian sampling.
#include "kernels/x86/simd.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "kernels/x86/avx512.h"
#include "kernels/x86/tanh_gaussian_simd.h"  // defines TanhGaussianSample

namespace bsac::kernels::simd {
namespace {

// 8 floats at p widened to double. (A vector conversion, not _mm512_cvtps_pd: GCC 12 warns on
// that intrinsic's undefined operand.)
__m512d Widen(const float* p) {
  using Float8 = float __attribute__((vector_size(32)));
  using Double8 = double __attribute__((vector_size(64)));
  return static_cast<__m512d>(
      __builtin_convertvector(static_cast<Float8>(_mm256_loadu_ps(p)), Double8));
}

// ---------------------------------------------------------------------------------------------
// Small inputs (dense layers)

using avx512::TailMask;  // lanes [0, rest) of 16

// Rows [i, i + R) of y for the transposed block: the R x O weights (and the biases) stay in
// registers, 64 samples at a time (R x 4 accumulators), y written once per element.
template <int O, int R>
void ProjectSmallForwardRows(float* y, const float* w, const float* b, const float* xt, int block,
                             int i, int batch, int s0, int len) {
  __m512 wv[R][O], bias[R];
  #pragma GCC unroll 32
  for (int r = 0; r < R; ++r) {
    bias[r] = b != nullptr ? _mm512_set1_ps(b[i + r]) : _mm512_setzero_ps();
    for (int j = 0; j < O; ++j) wv[r][j] = _mm512_set1_ps(w[int64_t{i + r} * O + j]);
  }
  for (int s = 0; s < len; s += 64) {
    __m512 acc[R][4];
    #pragma GCC unroll 32
    for (int r = 0; r < R; ++r) {
      #pragma GCC unroll 32
      for (int q = 0; q < 4; ++q) acc[r][q] = bias[r];
    }
    #pragma GCC unroll 32
    for (int j = 0; j < O; ++j) {
      #pragma GCC unroll 32
      for (int q = 0; q < 4; ++q) {
        __m512 x = _mm512_load_ps(xt + j * block + s + 16 * q);
        if constexpr (R > 1) __asm__("" : "+v"(x));  // one load for the R rows (see SmallDwTile)
        #pragma GCC unroll 32
        for (int r = 0; r < R; ++r) acc[r][q] = _mm512_fmadd_ps(wv[r][j], x, acc[r][q]);
      }
    }
    #pragma GCC unroll 32
    for (int r = 0; r < R; ++r) {
      float* out = y + int64_t{i + r} * batch + s0 + s;
      #pragma GCC unroll 32
      for (int q = 0; q < 4; ++q) {
        _mm512_mask_storeu_ps(out + 16 * q, TailMask(len - s - 16 * q), acc[r][q]);
      }
    }
  }
}

// Rows [i, i + R) for larger O (12-24), where R x O weights do not fit the registers: the
// weights come as broadcasts from memory (one per row and column, each feeding 4 FMAs), the 4
// input vectors of a column are loaded once for the R rows. 2 loads per 4 FMAs instead of 1 per
// FMA with the weights in registers and one row at a time.
template <int O, int R>
void ProjectSmallForwardRowsBroadcast(float* y, const float* w, const float* b, const float* xt,
                                      int block, int i, int batch, int s0, int len) {
  const float* wr = w + int64_t{i} * O;
  for (int s = 0; s < len; s += 64) {
    __m512 acc[R][4];
    #pragma GCC unroll 32
    for (int r = 0; r < R; ++r) {
      const __m512 bias = b != nullptr ? _mm512_set1_ps(b[i + r]) : _mm512_setzero_ps();
      #pragma GCC unroll 4
      for (int q = 0; q < 4; ++q) acc[r][q] = bias;
    }
    // Rolled, with the 4 input vectors as 4 variables: fully unrolled over an array of them,
    // GCC 12 spilled the inputs and the hoisted broadcasts to the stack and ran the FMAs as
    // chains of one accumulator between reloads (0.43 of the peak for O = 17; 0.85 now).
    #pragma GCC unroll 1
    for (int j = 0; j < O; ++j) {
      const float* col = xt + j * block + s;
      __m512 x0 = _mm512_load_ps(col), x1 = _mm512_load_ps(col + 16),
             x2 = _mm512_load_ps(col + 32), x3 = _mm512_load_ps(col + 48);
      // One load of each for the R rows (see SmallDwTile).
      __asm__("" : "+v"(x0), "+v"(x1), "+v"(x2), "+v"(x3));
      #pragma GCC unroll 32
      for (int r = 0; r < R; ++r) {
        __m512 wv = _mm512_set1_ps(wr[r * O + j]);
        __asm__("" : "+v"(wv));  // one broadcast for its 4 FMAs, not one folded into each
        acc[r][0] = _mm512_fmadd_ps(wv, x0, acc[r][0]);
        acc[r][1] = _mm512_fmadd_ps(wv, x1, acc[r][1]);
        acc[r][2] = _mm512_fmadd_ps(wv, x2, acc[r][2]);
        acc[r][3] = _mm512_fmadd_ps(wv, x3, acc[r][3]);
      }
    }
    #pragma GCC unroll 32
    for (int r = 0; r < R; ++r) {
      float* out = y + int64_t{i + r} * batch + s0 + s;
      #pragma GCC unroll 4
      for (int q = 0; q < 4; ++q) {
        _mm512_mask_storeu_ps(out + 16 * q, TailMask(len - s - 16 * q), acc[r][q]);
      }
    }
  }
}

// Rows [0, m) of y for one transposed block of samples [s0, s0 + len), padded to kForwardStep.
constexpr int kForwardStep = 64;
template <int O>
void ProjectSmallForwardBlock(float* y, const float* w, const float* b, const float* xt, int block,
                              int m, int batch, int s0, int len) {
  constexpr int kRows = O <= 11 ? 2 : 1;  // R x O weights + R x 4 + 1 <= 32 registers
  int i = 0;
  if constexpr (O > 11) {
    for (; i + 4 <= m; i += 4) {
      ProjectSmallForwardRowsBroadcast<O, 4>(y, w, b, xt, block, i, batch, s0, len);
    }
  }
  for (; i + kRows <= m; i += kRows) {
    ProjectSmallForwardRows<O, kRows>(y, w, b, xt, block, i, batch, s0, len);
  }
  for (; i < m; ++i) ProjectSmallForwardRows<O, 1>(y, w, b, xt, block, i, batch, s0, len);
}

// GCC vector shuffles (GCC 12's _mm512_shuffle_f32x4 and _mm512_permute_ps trip a false
// -Wmaybe-uninitialized on their undefined pass-through operand).
using Float16 = float __attribute__((vector_size(64)));
using Int16 = int __attribute__((vector_size(64)));
#if defined(__clang__)
// Clang has no __builtin_shuffle; it folds constant-index permutes into the same shuffles.
inline __m512 Shuffle(__m512 a, __m512 b, Int16 index) {
  return _mm512_permutex2var_ps(a, reinterpret_cast<__m512i>(index), b);
}
inline __m512 Shuffle(__m512 a, Int16 index) {
  return _mm512_permutexvar_ps(reinterpret_cast<__m512i>(index), a);
}
#else
inline __m512 Shuffle(__m512 a, __m512 b, Int16 index) {
  return reinterpret_cast<__m512>(
      __builtin_shuffle(reinterpret_cast<Float16>(a), reinterpret_cast<Float16>(b), index));
}
inline __m512 Shuffle(__m512 a, Int16 index) {
  return reinterpret_cast<__m512>(__builtin_shuffle(reinterpret_cast<Float16>(a), index));
}
#endif

// Lane j of the result = the sum of the 16 lanes of v[j]: a transpose-and-add tree (30 two-source
// shuffles and 15 adds for 16 sums, against about 5 instructions per sum one at a time). The
// tree leaves input slot k's sum in lane kLane(k); the inputs enter in the slots that undo that.
inline __m512 LaneSums16(const __m512 (&v)[16]) {
  constexpr int kSlot[16] = {0, 8, 4, 12, 1, 9, 5, 13, 2, 10, 6, 14, 3, 11, 7, 15};
  // Halves of 256 bits: t[p] = 8 partials of in[2p] (lanes 0-7) and of in[2p + 1] (8-15).
  const Int16 lo256 = {0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23};
  const Int16 hi256 = {8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31};
  // Then 128-bit chunks: u[q] chunk c = 4 partials of in[4q + c].
  const Int16 even128 = {0, 1, 2, 3, 8, 9, 10, 11, 16, 17, 18, 19, 24, 25, 26, 27};
  const Int16 odd128 = {4, 5, 6, 7, 12, 13, 14, 15, 20, 21, 22, 23, 28, 29, 30, 31};
  // Then pairs: w[r] chunk c = 2 partials of in[8r + c], then 2 of in[8r + 4 + c].
  const Int16 lo64 = {0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29};
  const Int16 hi64 = {2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31};
  // Last the single lanes, alternating between w[0] and w[1].
  const Int16 even32 = {0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30};
  const Int16 odd32 = {1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31};
  __m512 in[16], t[8], u[4], w[2];
  #pragma GCC unroll 16
  for (int j = 0; j < 16; ++j) in[kSlot[j]] = v[j];
  #pragma GCC unroll 8
  for (int p = 0; p < 8; ++p) {
    t[p] = _mm512_add_ps(Shuffle(in[2 * p], in[2 * p + 1], lo256),
                         Shuffle(in[2 * p], in[2 * p + 1], hi256));
  }
  #pragma GCC unroll 4
  for (int q = 0; q < 4; ++q) {
    u[q] = _mm512_add_ps(Shuffle(t[2 * q], t[2 * q + 1], even128),
                         Shuffle(t[2 * q], t[2 * q + 1], odd128));
  }
  #pragma GCC unroll 2
  for (int r = 0; r < 2; ++r) {
    w[r] = _mm512_add_ps(Shuffle(u[2 * r], u[2 * r + 1], lo64),
                         Shuffle(u[2 * r], u[2 * r + 1], hi64));
  }
  return _mm512_add_ps(Shuffle(w[0], w[1], even32), Shuffle(w[0], w[1], odd32));
}

// The 16 lanes of v widened to double and added pairwise: lanes i and i + 8 -> lane i.
// (_mm512_maskz_cvtps_pd: the unmasked intrinsic trips GCC 12's -Wmaybe-uninitialized, and a
// __builtin_convertvector came out as four 128-bit conversions.)
inline __m512d WidenedHalves(__m512 v) {
  using Float8 = float __attribute__((vector_size(32)));
  const Float16 f = reinterpret_cast<Float16>(v);
  const Float8 lo = __builtin_shufflevector(f, f, 0, 1, 2, 3, 4, 5, 6, 7);
  const Float8 hi = __builtin_shufflevector(f, f, 8, 9, 10, 11, 12, 13, 14, 15);
  return _mm512_add_pd(_mm512_maskz_cvtps_pd(0xFF, reinterpret_cast<__m256>(lo)),
                       _mm512_maskz_cvtps_pd(0xFF, reinterpret_cast<__m256>(hi)));
}

// The weight-gradient kernels stage each block of up to kDwBlock samples of the layer input as
// rows kDwStride floats apart (rows apart from 2 KB multiples: L1 sets), so that the R x O
// loads of the inner loop use fixed offsets.
constexpr int kDwBlock = 512, kDwStride = kDwBlock + 16;

// Rows r < R of dy (row r at dy + r * ldy) and columns [J, J + C) (C <= 16) of the O, over
// samples [0, len): stage[r * O + j] = sum_s dy[r, s] xt[j, s] (row j of xt at
// xt + j * kDwStride), and with kBias bias[8r .. 8r + 8) += the lane sums of dy's rows, in float
// over 128 samples and in double beyond (in memory: one more vector register per row made GCC
// spill an accumulator). R x C vector accumulators along the samples; each row's C sums then
// leave the registers as one vector. At J = 0 it is stored unmasked: its spare lanes land on
// later columns of the row or on the next row, which are written after it.
template <int O, int J, int C, int R, bool kBias>
void SmallDwTile(float* stage, double* bias, const float* dy, int64_t ldy, const float* xt,
                 int len) {
  static_assert(C >= 1 && C <= 16 && J + C <= O);
  __m512 acc[R][C];
  #pragma GCC unroll 32
  for (int r = 0; r < R; ++r) {
    for (int j = 0; j < C; ++j) acc[r][j] = _mm512_setzero_ps();
  }
  for (int s0 = 0; s0 < len; s0 += 128) {
    __m512 part[R];
    #pragma GCC unroll 32
    for (int r = 0; r < R; ++r) part[r] = _mm512_setzero_ps();
    const int end = std::min(len, s0 + 128);
    const auto step = [&](int s, __mmask16 mask) __attribute__((always_inline)) {
      __m512 d[R];
      #pragma GCC unroll 32
      for (int r = 0; r < R; ++r) {
        d[r] = _mm512_maskz_loadu_ps(mask, dy + r * ldy + s);
        if constexpr (kBias) part[r] = _mm512_add_ps(part[r], d[r]);
        // The next pass's rows, one line per line read: the hardware prefetcher alone leaves the
        // row starts to cache misses (the rest of a row's O > 12 columns reads it again from L1).
        if constexpr (J == 0) {
          _mm_prefetch(reinterpret_cast<const char*>(dy + (r + R) * ldy + s), _MM_HINT_T0);
        }
      }
      #pragma GCC unroll 32
      for (int j = 0; j < C; ++j) {
        __m512 xv = _mm512_maskz_loadu_ps(mask, xt + (J + j) * kDwStride + s);
        // One load for the R rows: without this GCC folds the load into each row's FMA, and
        // the loads, not the FMAs, set the pace (26 loads for 24 FMAs in the 12 x 2 tile).
        __asm__("" : "+v"(xv));
        #pragma GCC unroll 32
        for (int r = 0; r < R; ++r) acc[r][j] = _mm512_fmadd_ps(d[r], xv, acc[r][j]);
      }
    };
    int s = s0;
    for (; s + 16 <= end; s += 16) step(s, static_cast<__mmask16>(0xFFFF));
    if (s < end) step(s, TailMask(end - s));
    if constexpr (kBias) {
      #pragma GCC unroll 32
      for (int r = 0; r < R; ++r) {
        _mm512_store_pd(bias + 8 * r,
                        _mm512_add_pd(_mm512_load_pd(bias + 8 * r), WidenedHalves(part[r])));
      }
    }
  }
  if constexpr (R == 4 && J > 0) {
    // Four rows share a tree per 4 columns: lanes 4r .. 4r + 3 hold row r's sums.
    #pragma GCC unroll 4
    for (int j0 = 0; j0 < C; j0 += 4) {
      __m512 v[16];
      #pragma GCC unroll 16
      for (int e = 0; e < 16; ++e) {
        v[e] = j0 + e % 4 < C ? acc[e / 4][j0 + e % 4] : _mm512_setzero_ps();
      }
      const __m512 sums = LaneSums16(v);
      const __mmask16 cols = TailMask(std::min(4, C - j0));
      #pragma GCC unroll 4
      for (int r = 0; r < 4; ++r) {
        _mm512_mask_storeu_ps(stage + r * O + J + j0 - 4 * r,
                              static_cast<__mmask16>(cols << (4 * r)), sums);
      }
    }
    return;
  }
  #pragma GCC unroll 32
  for (int r = 0; r < R; ++r) {
    __m512 v[16];
    #pragma GCC unroll 16
    for (int j = 0; j < 16; ++j) v[j] = j < C ? acc[r][j] : _mm512_setzero_ps();
    if constexpr (J == 0) {
      _mm512_storeu_ps(stage + r * O, LaneSums16(v));
    } else {
      _mm512_mask_storeu_ps(stage + r * O + J, TailMask(C), LaneSums16(v));
    }
  }
}

// dw[rows x O] += dy xt^T over samples [0, len) (dy rows ldy apart), bias[r] += the row sums of
// dy with kBias (8 double lanes per row, bias[8r .. 8r + 8)). 16 rows at a time go through a
// stage buffer, so that dw is read and written in whole vectors (masked read-modify-writes of
// overlapping rows stall on store forwarding). O <= 14: two rows at a time, all columns.
// O > 14: columns [0, 12) two rows at a time, then the rest four rows (or two) at a time, so
// that every tile keeps at least as many FMAs as loads and fits the 32 registers.
template <int O, bool kBias>
void SmallDwBlock(float* dw, double* bias, const float* dy, int64_t ldy, const float* xt,
                  int rows, int len) {
  alignas(64) float stage[16 * O + 16];
  for (int g0 = 0; g0 < rows; g0 += 16) {
    const int g = std::min(16, rows - g0);
    const auto at = [&](int r) { return dy + (g0 + r) * ldy; };
    int r = 0;
    if constexpr (O <= 14) {
      for (; r + 2 <= g; r += 2) {
        SmallDwTile<O, 0, O, 2, kBias>(stage + r * O, bias + 8 * (g0 + r), at(r), ldy, xt, len);
      }
      for (; r < g; ++r) {
        SmallDwTile<O, 0, O, 1, kBias>(stage + r * O, bias + 8 * (g0 + r), at(r), ldy, xt, len);
      }
    } else {
      constexpr int kRest = O - 12, kRestRows = kRest <= 6 ? 4 : 2;
      for (; r + kRestRows <= g; r += kRestRows) {
        for (int q = r; q < r + kRestRows; q += 2) {
          SmallDwTile<O, 0, 12, 2, kBias>(stage + q * O, bias + 8 * (g0 + q), at(q), ldy, xt, len);
        }
        SmallDwTile<O, 12, kRest, kRestRows, false>(stage + r * O, nullptr, at(r), ldy, xt, len);
      }
      for (; r < g; ++r) {
        SmallDwTile<O, 0, 12, 1, kBias>(stage + r * O, bias + 8 * (g0 + r), at(r), ldy, xt, len);
        SmallDwTile<O, 12, kRest, 1, false>(stage + r * O, nullptr, at(r), ldy, xt, len);
      }
    }
    float* out = dw + int64_t{g0} * O;
    const int count = g * O;
    for (int e = 0; e < count; e += 16) {
      const __mmask16 mask = TailMask(count - e);
      _mm512_mask_storeu_ps(out + e, mask,
                            _mm512_add_ps(_mm512_maskz_loadu_ps(mask, out + e),
                                          _mm512_load_ps(stage + e)));
    }
  }
}

}  // namespace
}  // namespace bsac::kernels::simd

#include "kernels/x86/small_kernels.h"

namespace bsac::kernels::simd {
namespace {

// ---------------------------------------------------------------------------------------------
// The batch-1 product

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
// once, so the row loop issues one load per FMA (the weights) instead of two. Within the whole
// 64-float blocks vector v goes to chain v % 4, the remaining whole vectors to chain 0, the
// masked tail to chain 1. Vectors from NV on must be zero in x: they would add exact zeros
// (chains start at +0, and +0 + -0 = +0), so their weights are not read. Rows go 16 at a time,
// their lanes summed by one transposing reduction (LaneSums16: 45 operations for 16 rows where
// a horizontal sum per row took about 12 each) and stored by store16; the last m % 16 rows one
// by one (Sum, store). Groups start at row 0, so a call over rows [r0, r1), r0 a multiple of 16
// and r1 a multiple of 16 or m, gives its rows the bits of the whole call.
template <int NV, class Store, class Store16>
void GemvRowsXInRegisters(int m, int k, const float* a, int lda, const float* x,
                          const Store& store, const Store16& store16) {
  const int full = k / 16, blocked = k / 64 * 4;
  const __mmask16 tail = static_cast<__mmask16>((1u << (k - 16 * full)) - 1u);
  __m512 xv[NV];
  #pragma GCC unroll 24
  for (int v = 0; v < NV; ++v) {
    xv[v] = v < full ? _mm512_loadu_ps(x + 16 * v) : _mm512_maskz_loadu_ps(tail, x + 16 * v);
    __asm__("" : "+v"(xv[v]));  // kept in registers for all rows
  }
  // Row i's 4 chains, added: (c0 + c1) + (c2 + c3).
  auto row = [&](int i) {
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
    return _mm512_add_ps(_mm512_add_ps(c[0], c[1]), _mm512_add_ps(c[2], c[3]));
  };
  int i = 0;
  for (; i + 16 <= m; i += 16) {
    __m512 rows[16];
    #pragma GCC unroll 16
    for (int q = 0; q < 16; ++q) rows[q] = row(i + q);
    store16(i, LaneSums16(rows));
  }
  for (; i < m; ++i) store(i, Sum(row(i)));
}

// k <= 16 * 24 = 384: 24 vectors of x, 4 chains and the row's vector fit the 32 registers.
constexpr int kMaxXVectors = 24;

template <class Store, class Store16, int... NV>
void XInRegistersTable(int m, int k, int nv, const float* a, int lda, const float* x,
                       const Store& store, const Store16& store16,
                       std::integer_sequence<int, NV...>) {
  // One call of the instance for nv vectors (NV + 1 = nv).
  ((NV + 1 == nv ? (GemvRowsXInRegisters<NV + 1>(m, k, a, lda, x, store, store16), 0) : 0), ...);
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
template <class Store, class Store16>
void XInRegisters(int m, int k, const float* a, int lda, const float* x, const Store& store,
                  const Store16& store16) {
  const int nv = UsedVectors(k, x);
  if (nv == 0) {
    for (int i = 0; i < m; ++i) store(i, 0.0f);
    return;
  }
  XInRegistersTable(m, k, nv, a, lda, x, store, store16,
                    std::make_integer_sequence<int, kMaxXVectors>());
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
  // 16 sums at once: y[i, i + 16) = alpha dots (+ beta y), in vectors where y is contiguous.
  auto store16 = [&](int i, __m512 dots) {
    if (incy != 1) {
      alignas(64) float lanes[16];
      _mm512_store_ps(lanes, dots);
      for (int q = 0; q < 16; ++q) store(i + q, lanes[q]);
      return;
    }
    __m512 out = _mm512_mul_ps(_mm512_set1_ps(alpha), dots);
    if (beta != 0.0f) out = _mm512_fmadd_ps(_mm512_set1_ps(beta), _mm512_loadu_ps(y + i), out);
    _mm512_storeu_ps(y + i, out);
  };
  if (k >= 64 && k <= 16 * kMaxXVectors) {
    // x in registers: one load per FMA instead of two (measured: docs/bench-log/).
    XInRegisters(m, k, a, lda, x, store, store16);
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
  // Short rows (the state projection's O = 11, 17; parent actions): 16 rows at a time, one
  // transposing reduction (LaneSums16) for the 16 (at these lengths the sums, not the FMAs, set
  // the pace), then 8 at a time and one by one. Groups start at row 0, as in
  // GemvRowsXInRegisters.
  int i = 0;
  for (; i + 16 <= m; i += 16) {
    const float* r = a + static_cast<ptrdiff_t>(i) * lda;
    __m512 acc[16];
    #pragma GCC unroll 16
    for (int q = 0; q < 16; ++q) acc[q] = _mm512_setzero_ps();
    for (int j = 0; j < k16; j += 16) {
      __m512 xv = _mm512_loadu_ps(x + j);
      __asm__("" : "+v"(xv));  // one load for the 16 rows
      #pragma GCC unroll 16
      for (int q = 0; q < 16; ++q) {
        acc[q] =
            _mm512_fmadd_ps(_mm512_loadu_ps(r + static_cast<ptrdiff_t>(q) * lda + j), xv, acc[q]);
      }
    }
    if (tail != 0) {
      __m512 xv = _mm512_maskz_loadu_ps(tail, x + k16);
      __asm__("" : "+v"(xv));
      #pragma GCC unroll 16
      for (int q = 0; q < 16; ++q) {
        acc[q] = _mm512_fmadd_ps(
            _mm512_maskz_loadu_ps(tail, r + static_cast<ptrdiff_t>(q) * lda + k16), xv, acc[q]);
      }
    }
    store16(i, LaneSums16(acc));
  }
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

}  // namespace

void AddRowSums(float* db, const float* dy, int n, int batch) {
  // Widen 8 floats at a time to double, 4 accumulator chains: Eigen's cast().sum() is a large
  // part of a wide layer's backward at large batches (measured: docs/bench-log/).
  for (int i = 0; i < n; ++i) {
    const float* row = dy + static_cast<ptrdiff_t>(i) * batch;
    __m512d c0 = _mm512_setzero_pd(), c1 = c0, c2 = c0, c3 = c0;
    int s = 0;
    for (; s + 32 <= batch; s += 32) {
      c0 = _mm512_add_pd(c0, Widen(row + s));
      c1 = _mm512_add_pd(c1, Widen(row + s + 8));
      c2 = _mm512_add_pd(c2, Widen(row + s + 16));
      c3 = _mm512_add_pd(c3, Widen(row + s + 24));
    }
    for (; s + 8 <= batch; s += 8) {
      c0 = _mm512_add_pd(c0, Widen(row + s));
    }
    alignas(64) double lanes[8];
    _mm512_store_pd(lanes, _mm512_add_pd(_mm512_add_pd(c0, c1), _mm512_add_pd(c2, c3)));
    double sum = 0.0;
    for (double v : lanes) sum += v;
    for (; s < batch; ++s) sum += row[s];
    db[i] += static_cast<float>(sum);
  }
}

bool BatchOneProduct(int m, int k, float alpha, const float* a, int lda, const float* x,
                     float beta, float* y, int incy) {
  GemvRowsAvx512(m, k, alpha, a, lda, x, beta, y, incy);
  return true;
}

int BatchOneZeroGranule() { return 16; }

bool XsmmLeads(int, int, int) { return true; }

}  // namespace bsac::kernels::simd
