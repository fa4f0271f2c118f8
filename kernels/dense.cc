#include "kernels/dense.h"

#include <Eigen/Core>

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
#include <immintrin.h>

#include "kernels/avx2_util.h"
// Register kernels for small inputs (AVX-512 or AVX2 + FMA); without them OpenBLAS takes all.
#define BSAC_SMALL_KERNELS 1
#endif

#include <algorithm>
#include <array>
#include <utility>

#include "kernels/gemm.h"

namespace bsac::kernels {
namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<RowMatrix>;
using ConstVectorMap = Eigen::Map<const Eigen::VectorXf>;

// y[N x B] = b broadcast along rows (or zero): the GEMM then accumulates into it.
// (Plain fills: Eigen's colwise broadcast is a measurable part of a batch-1 actor forward.)
void InitWithBias(float* y, const float* b, int n, int batch) {
  if (b == nullptr) {
    std::fill_n(y, static_cast<ptrdiff_t>(n) * batch, 0.0f);
  } else if (batch == 1) {
    std::copy_n(b, n, y);
  } else {
    for (int i = 0; i < n; ++i) std::fill_n(y + static_cast<ptrdiff_t>(i) * batch, batch, b[i]);
  }
}

#if defined(__AVX512F__)
// 8 floats at p widened to double. (A vector conversion, not _mm512_cvtps_pd: GCC 12 warns on
// that intrinsic's undefined operand.)
__m512d Widen(const float* p) {
  using Float8 = float __attribute__((vector_size(32)));
  using Double8 = double __attribute__((vector_size(64)));
  return static_cast<__m512d>(
      __builtin_convertvector(static_cast<Float8>(_mm256_loadu_ps(p)), Double8));
}
#endif

#if defined(BSAC_SMALL_KERNELS)
// The state projection for small observations (Hopper 11, Walker2d 17), and the weight gradient
// of any dense layer with K <= 24 inputs (the action parts of critics, parents' actions): a GEMM
// with K this small leaves OpenBLAS far below the FMA peak, so register kernels take them.
// Below kSmallMinBatch samples the padding to whole vectors costs more than it saves (batch 1
// is a GEMV in gemm.cc).
constexpr int kSmallObs = 24, kSmallMinBatch = 32;

// Samples [s0, s0 + len) of obs[B x O] transposed into xt[O x kBlock], zero-padded to `padded`.
template <int O>
void TransposeBlock(float* xt, int block, const float* obs, int s0, int len, int padded) {
  for (int s = 0; s < len; ++s) {
    const float* row = obs + int64_t{s0 + s} * O;
    for (int j = 0; j < O; ++j) xt[j * block + s] = row[j];
  }
  for (int j = 0; j < O; ++j) {
    for (int s = len; s < padded; ++s) xt[j * block + s] = 0.0f;
  }
}

#endif

#if defined(__AVX512F__)
// Lanes [0, rest) of 16 (none for rest <= 0).
__mmask16 TailMask(int rest) {
  if (rest <= 0) return 0;
  return rest >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << rest) - 1);
}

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
  for (int s = 0; s < len; s += 64) {
    __m512 acc[R][4];
    #pragma GCC unroll 32
    for (int r = 0; r < R; ++r) {
      const __m512 bias = b != nullptr ? _mm512_set1_ps(b[i + r]) : _mm512_setzero_ps();
      #pragma GCC unroll 4
      for (int q = 0; q < 4; ++q) acc[r][q] = bias;
    }
    #pragma GCC unroll 32
    for (int j = 0; j < O; ++j) {
      __m512 x[4];
      #pragma GCC unroll 4
      for (int q = 0; q < 4; ++q) {
        x[q] = _mm512_load_ps(xt + j * block + s + 16 * q);
        __asm__("" : "+v"(x[q]));  // one load for the R rows (see SmallDwTile)
      }
      #pragma GCC unroll 32
      for (int r = 0; r < R; ++r) {
        const __m512 wv = _mm512_set1_ps(w[int64_t{i + r} * O + j]);
        #pragma GCC unroll 4
        for (int q = 0; q < 4; ++q) acc[r][q] = _mm512_fmadd_ps(wv, x[q], acc[r][q]);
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

#elif defined(BSAC_SMALL_KERNELS)
// AVX2 + FMA (16 registers of 8 floats): the same kernels with tiles cut to 16 registers.

using avx2::LaneSums;
using avx2::TailMask;

// Rows [i, i + R) of y for the transposed block, 16 samples at a time: the weights come as
// broadcasts from memory, the 2 input vectors of a column are loaded once for the R rows (R = 6:
// 12 accumulators + 2 inputs + 1 weight; 8 loads per 12 FMAs).
template <int O, int R>
void ProjectSmallForwardRows8(float* y, const float* w, const float* b, const float* xt,
                              int block, int i, int batch, int s0, int len) {
  const float* wi = w + int64_t{i} * O;
  for (int s = 0; s < len; s += 16) {
    // The weights at constant offsets from one register: without this GCC hoists the R x O
    // addresses out of the loop and spills them, one more load per broadcast.
    __asm__("" : "+r"(wi));
    __m256 acc[R][2];
    #pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      acc[r][0] = acc[r][1] = b != nullptr ? _mm256_set1_ps(b[i + r]) : _mm256_setzero_ps();
    }
    #pragma GCC unroll 24
    for (int j = 0; j < O; ++j) {
      __m256 x0 = _mm256_load_ps(xt + j * block + s), x1 = _mm256_load_ps(xt + j * block + s + 8);
      __asm__("" : "+x"(x0), "+x"(x1));  // one load for the R rows (see SmallDwTile8)
      #pragma GCC unroll 8
      for (int r = 0; r < R; ++r) {
        const __m256 wv = _mm256_broadcast_ss(wi + r * O + j);
        acc[r][0] = _mm256_fmadd_ps(wv, x0, acc[r][0]);
        acc[r][1] = _mm256_fmadd_ps(wv, x1, acc[r][1]);
      }
    }
    #pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      float* out = y + int64_t{i + r} * batch + s0 + s;
      if (len - s >= 16) {
        _mm256_storeu_ps(out, acc[r][0]);
        _mm256_storeu_ps(out + 8, acc[r][1]);
      } else {
        _mm256_maskstore_ps(out, TailMask(len - s), acc[r][0]);
        _mm256_maskstore_ps(out + 8, TailMask(len - s - 8), acc[r][1]);
      }
    }
  }
}

// The tiles above read the transposed block 16 samples at a time, so it is padded to that.
constexpr int kForwardStep = 16;
template <int O>
void ProjectSmallForwardBlock(float* y, const float* w, const float* b, const float* xt, int block,
                              int m, int batch, int s0, int len) {
  // 6-row tiles for every O: for O <= 11 a row with its weights in registers (one load per
  // FMA) fits too, but is slower at large batches (measured: docs/bench-log/).
  int i = 0;
  for (; i + 6 <= m; i += 6) ProjectSmallForwardRows8<O, 6>(y, w, b, xt, block, i, batch, s0, len);
  for (; i < m; ++i) ProjectSmallForwardRows8<O, 1>(y, w, b, xt, block, i, batch, s0, len);
}

// Blocks of 256 samples: 17 staged rows of the input (18 KB) stay in a 32 KB L1.
constexpr int kDwBlock = 256, kDwStride = kDwBlock + 16;

// Rows r < R of dy (row r at dy + r * ldy) and columns [J, J + C) of the O, over samples
// [0, len): dw[r * O + J + j] += sum_s dy[r, s] xt[J + j, s], and with kBias
// bias[8r .. 8r + 8) += the lane sums of dy's rows (in float over 128 samples, then double).
// R x C accumulators along the samples; each dy vector feeds C FMAs, each input vector R.
template <int O, int J, int C, int R, bool kBias>
void SmallDwTile8(float* dw, double* bias, const float* dy, int64_t ldy, const float* xt,
                  int len) {
  static_assert(C >= 1 && C <= 8 && J + C <= O);
  static_assert(R * C + R + 1 + (kBias ? R : 0) <= 16, "the tile must fit 16 registers");
  __m256 acc[R][C];
  #pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    #pragma GCC unroll 8
    for (int j = 0; j < C; ++j) acc[r][j] = _mm256_setzero_ps();
  }
  for (int s0 = 0; s0 < len; s0 += 128) {
    __m256 part[R];
    #pragma GCC unroll 8
    for (int r = 0; r < R; ++r) part[r] = _mm256_setzero_ps();
    const int end = std::min(len, s0 + 128);
    const auto step = [&](int s, bool full, __m256i mask) __attribute__((always_inline)) {
      __m256 d[R];
      #pragma GCC unroll 8
      for (int r = 0; r < R; ++r) {
        d[r] = full ? _mm256_loadu_ps(dy + r * ldy + s) : _mm256_maskload_ps(dy + r * ldy + s, mask);
        if constexpr (kBias) part[r] = _mm256_add_ps(part[r], d[r]);
        if constexpr (J == 0) {
          _mm_prefetch(reinterpret_cast<const char*>(dy + (r + R) * ldy + s), _MM_HINT_T0);
        }
      }
      #pragma GCC unroll 8
      for (int j = 0; j < C; ++j) {
        const float* xp = xt + (J + j) * kDwStride + s;
        __m256 xv = full ? _mm256_load_ps(xp) : _mm256_maskload_ps(xp, mask);
        // One load for the R rows: GCC would fold it into each row's FMA.
        if constexpr (R > 1) __asm__("" : "+x"(xv));
        #pragma GCC unroll 8
        for (int r = 0; r < R; ++r) acc[r][j] = _mm256_fmadd_ps(d[r], xv, acc[r][j]);
      }
    };
    int s = s0;
    for (; s + 8 <= end; s += 8) step(s, true, _mm256_setzero_si256());
    if (s < end) step(s, false, TailMask(end - s));
    if constexpr (kBias) {
      #pragma GCC unroll 8
      for (int r = 0; r < R; ++r) {
        double* l = bias + 8 * r;
        _mm256_storeu_pd(l, _mm256_add_pd(_mm256_loadu_pd(l),
                                          _mm256_cvtps_pd(_mm256_castps256_ps128(part[r]))));
        _mm256_storeu_pd(l + 4, _mm256_add_pd(_mm256_loadu_pd(l + 4),
                                              _mm256_cvtps_pd(_mm256_extractf128_ps(part[r], 1))));
      }
    }
  }
  #pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    __m256 v[8];
    #pragma GCC unroll 8
    for (int j = 0; j < 8; ++j) v[j] = j < C ? acc[r][j] : _mm256_setzero_ps();
    alignas(32) float sums[8];
    _mm256_store_ps(sums, LaneSums(v));
    #pragma GCC unroll 8
    for (int j = 0; j < C; ++j) dw[r * O + J + j] += sums[j];
  }
}

// Columns [J, O) for R rows: the first tile (J = 0) with the bias sums and 5 columns, the rest
// 6 at a time (2 rows: 2 x 6 accumulators + 2 dy + 1 input).
template <int O, int J, int R, bool kBias>
void SmallDwColumns8(float* dw, double* bias, const float* dy, int64_t ldy, const float* xt,
                     int len) {
  if constexpr (J < O) {
    constexpr int C = std::min(J == 0 && kBias ? 5 : 6, O - J);
    SmallDwTile8<O, J, C, R, kBias && J == 0>(dw, bias, dy, ldy, xt, len);
    SmallDwColumns8<O, J + C, R, kBias>(dw, bias, dy, ldy, xt, len);
  }
}

// dw[rows x O] += dy xt^T over samples [0, len), two rows at a time; bias as SmallDwTile8.
template <int O, bool kBias>
void SmallDwBlock(float* dw, double* bias, const float* dy, int64_t ldy, const float* xt,
                  int rows, int len) {
  int r = 0;
  for (; r + 2 <= rows; r += 2) {
    SmallDwColumns8<O, 0, 2, kBias>(dw + r * O, bias + 8 * r, dy + r * ldy, ldy, xt, len);
  }
  for (; r < rows; ++r) {
    SmallDwColumns8<O, 0, 1, kBias>(dw + r * O, bias + 8 * r, dy + r * ldy, ldy, xt, len);
  }
}
#endif

#if defined(BSAC_SMALL_KERNELS)
// y[i, s] = b[i] + sum_j w[i, j] obs[s, j], in blocks of 512 samples transposed on the stack.
template <int O>
void ProjectSmallForward(float* y, const float* w, const float* b, const float* obs, int m,
                         int batch) {
  constexpr int kBlock = 512;
  alignas(64) float xt[O * kBlock];
  for (int s0 = 0; s0 < batch; s0 += kBlock) {
    const int len = std::min(kBlock, batch - s0);
    const int padded = (len + kForwardStep - 1) / kForwardStep * kForwardStep;
    TransposeBlock<O>(xt, kBlock, obs, s0, len, padded);
    ProjectSmallForwardBlock<O>(y, w, b, xt, kBlock, m, batch, s0, len);
  }
}

// dw[M x O] += dy x^T and db[M] += row sums of dy (db may be null), for K = O <= kSmallObs
// inputs: x is either feature-major [O x B] (a dense layer's input) or, with `batch_major`,
// observations [B x O]; either is staged kDwBlock samples at a time. Rows go 512 at a time, so
// that their bias lane sums stay in double (on the stack) across the sample blocks.
template <int O>
void SmallDw(float* dw, float* db, const float* dy, const float* x, int m, int batch,
             bool batch_major) {
  constexpr int kChunk = 512;
  alignas(64) float xt[O * kDwStride];
  alignas(64) double bias[8 * kChunk];
  for (int c0 = 0; c0 < m; c0 += kChunk) {
    const int rows = std::min(kChunk, m - c0);
    std::fill_n(bias, 8 * rows, 0.0);
    for (int s0 = 0; s0 < batch; s0 += kDwBlock) {
      const int len = std::min(kDwBlock, batch - s0);
      if (batch_major) {
        TransposeBlock<O>(xt, kDwStride, x, s0, len, len);
      } else {
        for (int j = 0; j < O; ++j) {
          std::copy_n(x + int64_t{j} * batch + s0, len, xt + j * kDwStride);
        }
      }
      const float* dyb = dy + int64_t{c0} * batch + s0;
      if (db != nullptr) {
        SmallDwBlock<O, true>(dw + int64_t{c0} * O, bias, dyb, batch, xt, rows, len);
      } else {
        SmallDwBlock<O, false>(dw + int64_t{c0} * O, bias, dyb, batch, xt, rows, len);
      }
    }
    if (db != nullptr) {
      for (int r = 0; r < rows; ++r) {
        const double* l = bias + 8 * r;
        const double sum = ((l[0] + l[1]) + (l[2] + l[3])) + ((l[4] + l[5]) + (l[6] + l[7]));
        db[c0 + r] += static_cast<float>(sum);
      }
    }
  }
}

using SmallForward = void (*)(float*, const float*, const float*, const float*, int, int);
using SmallBackward = void (*)(float*, float*, const float*, const float*, int, int, bool);

template <size_t... I>
constexpr std::array<SmallForward, sizeof...(I)> ForwardTable(std::index_sequence<I...>) {
  return {&ProjectSmallForward<static_cast<int>(I) + 1>...};
}
template <size_t... I>
constexpr std::array<SmallBackward, sizeof...(I)> BackwardTable(std::index_sequence<I...>) {
  return {&SmallDw<static_cast<int>(I) + 1>...};
}
// Entry o - 1 is the kernel for O = o.
constexpr auto kSmallForward = ForwardTable(std::make_index_sequence<kSmallObs>());
constexpr auto kSmallBackward = BackwardTable(std::make_index_sequence<kSmallObs>());
#endif

}  // namespace

void AddRowSums(float* db, const float* dy, int n, int batch) {
#if defined(__AVX512F__)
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
#elif defined(BSAC_SMALL_KERNELS)
  // The same with 4 doubles per vector; short rows (as at batch 1) in a plain double loop.
  if (batch < 16) {
    for (int i = 0; i < n; ++i) {
      double sum = 0.0;
      for (int s = 0; s < batch; ++s) sum += dy[static_cast<ptrdiff_t>(i) * batch + s];
      db[i] += static_cast<float>(sum);
    }
    return;
  }
  for (int i = 0; i < n; ++i) {
    const float* row = dy + static_cast<ptrdiff_t>(i) * batch;
    __m256d c0 = _mm256_setzero_pd(), c1 = c0, c2 = c0, c3 = c0;
    int s = 0;
    for (; s + 16 <= batch; s += 16) {
      c0 = _mm256_add_pd(c0, _mm256_cvtps_pd(_mm_loadu_ps(row + s)));
      c1 = _mm256_add_pd(c1, _mm256_cvtps_pd(_mm_loadu_ps(row + s + 4)));
      c2 = _mm256_add_pd(c2, _mm256_cvtps_pd(_mm_loadu_ps(row + s + 8)));
      c3 = _mm256_add_pd(c3, _mm256_cvtps_pd(_mm_loadu_ps(row + s + 12)));
    }
    for (; s + 4 <= batch; s += 4) c0 = _mm256_add_pd(c0, _mm256_cvtps_pd(_mm_loadu_ps(row + s)));
    alignas(32) double lanes[4];
    _mm256_store_pd(lanes, _mm256_add_pd(_mm256_add_pd(c0, c1), _mm256_add_pd(c2, c3)));
    double sum = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
    for (; s < batch; ++s) sum += row[s];
    db[i] += static_cast<float>(sum);
  }
#else
  for (int i = 0; i < n; ++i) {
    db[i] += static_cast<float>(
        Eigen::Map<const Eigen::VectorXf>(dy + static_cast<ptrdiff_t>(i) * batch, batch)
            .cast<double>()
            .sum());
  }
#endif
}

void DenseForward(float* y, const float* w, const float* b, const float* x, int n, int k, int batch,
                  bool accumulate) {
  if (!accumulate) InitWithBias(y, b, n, batch);
  else if (b != nullptr) MatrixMap(y, n, batch).colwise() += ConstVectorMap(b, n);
  // y += w x
  Gemm(Trans::kNo, Trans::kNo, n, batch, k, 1.0f, w, k, x, batch, 1.0f, y, batch);
}

void DenseBackward(float* dx, float* dw, float* db, const float* dy, const float* w,
                   const float* x, int n, int k, int batch, bool accumulate_dx) {
  // dw += dy x^T, db += row sums of dy
#if defined(BSAC_SMALL_KERNELS)
  if (k >= 1 && k <= kSmallObs && batch >= kSmallMinBatch) {
    kSmallBackward[k - 1](dw, db, dy, x, n, batch, /*batch_major=*/false);
  } else {
    Gemm(Trans::kNo, Trans::kYes, n, k, batch, 1.0f, dy, batch, x, batch, 1.0f, dw, k);
    if (db != nullptr) AddRowSums(db, dy, n, batch);
  }
#else
  Gemm(Trans::kNo, Trans::kYes, n, k, batch, 1.0f, dy, batch, x, batch, 1.0f, dw, k);
  if (db != nullptr) AddRowSums(db, dy, n, batch);
#endif
  // dx = w^T dy
  if (dx != nullptr) {
    Gemm(Trans::kYes, Trans::kNo, k, batch, n, 1.0f, w, k, dy, batch, accumulate_dx ? 1.0f : 0.0f,
         dx, batch);
  }
}

void DenseBackwardInput(float* dx, const float* dy, const float* w, int n, int k, int batch) {
  Gemm(Trans::kYes, Trans::kNo, k, batch, n, 1.0f, w, k, dy, batch, 0.0f, dx, batch);
}

void StateProjectionForward(float* y, const float* w, const float* b, const float* obs, int m,
                            int o, int batch) {
#if defined(BSAC_SMALL_KERNELS)
  if (o >= 1 && o <= kSmallObs && batch >= kSmallMinBatch) {
    kSmallForward[o - 1](y, w, b, obs, m, batch);
    return;
  }
#endif
  InitWithBias(y, b, m, batch);
  // y += w obs^T
  Gemm(Trans::kNo, Trans::kYes, m, batch, o, 1.0f, w, o, obs, o, 1.0f, y, batch);
}

void StateProjectionBackward(float* dw, float* db, const float* dy, const float* obs, int m,
                             int o, int batch) {
  // dw += dy obs, db += row sums of dy
#if defined(BSAC_SMALL_KERNELS)
  if (o >= 1 && o <= kSmallObs && batch >= kSmallMinBatch) {
    kSmallBackward[o - 1](dw, db, dy, obs, m, batch, /*batch_major=*/true);
    return;
  }
#endif
  Gemm(Trans::kNo, Trans::kNo, m, o, batch, 1.0f, dy, batch, obs, o, 1.0f, dw, o);
  if (db != nullptr) AddRowSums(db, dy, m, batch);
}

void DenseForwardGrouped(float* y, const float* w, const float* b, const float* x, int groups,
                         int n, int k, int batch) {
  const ptrdiff_t ys = static_cast<ptrdiff_t>(n) * batch, ws = static_cast<ptrdiff_t>(n) * k,
                  xs = static_cast<ptrdiff_t>(k) * batch;
  for (int g = 0; g < groups; ++g) {
    DenseForward(y + g * ys, w + g * ws, b == nullptr ? nullptr : b + g * n, x + g * xs, n, k,
                 batch);
  }
}

void DenseBackwardGrouped(float* dx, float* dw, float* db, const float* dy, const float* w,
                          const float* x, int groups, int n, int k, int batch) {
  const ptrdiff_t ys = static_cast<ptrdiff_t>(n) * batch, ws = static_cast<ptrdiff_t>(n) * k,
                  xs = static_cast<ptrdiff_t>(k) * batch;
  for (int g = 0; g < groups; ++g) {
    DenseBackward(dx == nullptr ? nullptr : dx + g * xs, dw + g * ws,
                  db == nullptr ? nullptr : db + g * n, dy + g * ys, w + g * ws, x + g * xs, n, k,
                  batch);
  }
}

void DenseForwardReference(float* y, const float* w, const float* b, const float* x, int n, int k,
                           int batch, bool accumulate) {
  for (int i = 0; i < n; ++i) {
    for (int s = 0; s < batch; ++s) {
      double sum = b == nullptr ? 0.0 : b[i];
      for (int j = 0; j < k; ++j) sum += double{w[i * k + j]} * x[j * batch + s];
      float& out = y[i * batch + s];
      out = static_cast<float>(accumulate ? out + sum : sum);
    }
  }
}

void DenseBackwardReference(float* dx, float* dw, float* db, const float* dy, const float* w,
                            const float* x, int n, int k, int batch, bool accumulate_dx) {
  for (int i = 0; i < n; ++i) {
    double bsum = 0.0;
    for (int s = 0; s < batch; ++s) bsum += dy[i * batch + s];
    if (db != nullptr) db[i] += static_cast<float>(bsum);
    for (int j = 0; j < k; ++j) {
      double sum = 0.0;
      for (int s = 0; s < batch; ++s) sum += double{dy[i * batch + s]} * x[j * batch + s];
      dw[i * k + j] += static_cast<float>(sum);
    }
  }
  if (dx == nullptr) return;
  for (int j = 0; j < k; ++j) {
    for (int s = 0; s < batch; ++s) {
      double sum = accumulate_dx ? dx[j * batch + s] : 0.0;
      for (int i = 0; i < n; ++i) sum += double{w[i * k + j]} * dy[i * batch + s];
      dx[j * batch + s] = static_cast<float>(sum);
    }
  }
}

void StateProjectionForwardReference(float* y, const float* w, const float* b, const float* obs,
                                     int m, int o, int batch) {
  for (int i = 0; i < m; ++i) {
    for (int s = 0; s < batch; ++s) {
      double sum = b == nullptr ? 0.0 : b[i];
      for (int j = 0; j < o; ++j) sum += double{w[i * o + j]} * obs[s * o + j];
      y[i * batch + s] = static_cast<float>(sum);
    }
  }
}

void StateProjectionBackwardReference(float* dw, float* db, const float* dy, const float* obs,
                                      int m, int o, int batch) {
  for (int i = 0; i < m; ++i) {
    double bsum = 0.0;
    for (int s = 0; s < batch; ++s) bsum += dy[i * batch + s];
    if (db != nullptr) db[i] += static_cast<float>(bsum);
    for (int j = 0; j < o; ++j) {
      double sum = 0.0;
      for (int s = 0; s < batch; ++s) sum += double{dy[i * batch + s]} * obs[s * o + j];
      dw[i * o + j] += static_cast<float>(sum);
    }
  }
}

}  // namespace bsac::kernels
