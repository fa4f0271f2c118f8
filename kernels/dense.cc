#include "kernels/dense.h"

#include <Eigen/Core>

#if defined(__AVX512F__)
#include <immintrin.h>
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
// (Plain fills: Eigen's colwise broadcast was 9% of a batch-1 actor forward.)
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

#if defined(__AVX512F__)
// The state projection for small observations (Hopper 11, Walker2d 17): a GEMM with K = O this
// small leaves OpenBLAS at 0.2-0.5 of the FMA peak, so these register kernels take O <= 24.
// Below kSmallMinBatch samples the padding to whole vectors costs more than it saves (batch 1
// is a GEMV in gemm.cc).
constexpr int kSmallObs = 24, kSmallMinBatch = 32;

// Lanes [0, rest) of 16 (none for rest <= 0).
__mmask16 TailMask(int rest) {
  if (rest <= 0) return 0;
  return rest >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << rest) - 1);
}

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
        const __m512 x = _mm512_load_ps(xt + j * block + s + 16 * q);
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

// y[i, s] = b[i] + sum_j w[i, j] obs[s, j], in blocks of 512 samples transposed on the stack.
template <int O>
void ProjectSmallForward(float* y, const float* w, const float* b, const float* obs, int m,
                         int batch) {
  constexpr int kBlock = 512, kRows = O <= 11 ? 2 : 1;  // R x O weights + R x 4 + 1 <= 32 registers
  alignas(64) float xt[O * kBlock];
  for (int s0 = 0; s0 < batch; s0 += kBlock) {
    const int len = std::min(kBlock, batch - s0), padded = (len + 63) & ~63;
    TransposeBlock<O>(xt, kBlock, obs, s0, len, padded);
    int i = 0;
    for (; i + kRows <= m; i += kRows) {
      ProjectSmallForwardRows<O, kRows>(y, w, b, xt, kBlock, i, batch, s0, len);
    }
    for (; i < m; ++i) ProjectSmallForwardRows<O, 1>(y, w, b, xt, kBlock, i, batch, s0, len);
  }
}

// GCC vector shuffles (GCC 12's _mm512_shuffle_f32x4 and _mm512_permute_ps trip a false
// -Wmaybe-uninitialized on their undefined pass-through operand).
using Float16 = float __attribute__((vector_size(64)));
using Int16 = int __attribute__((vector_size(64)));
inline __m512 Shuffle(__m512 a, __m512 b, Int16 index) {
  return reinterpret_cast<__m512>(
      __builtin_shuffle(reinterpret_cast<Float16>(a), reinterpret_cast<Float16>(b), index));
}
inline __m512 Shuffle(__m512 a, Int16 index) {
  return reinterpret_cast<__m512>(__builtin_shuffle(reinterpret_cast<Float16>(a), index));
}

// The lane sums of a, b, c, d (in this order) added to dst[0..count): 256- then 128-bit halves
// folded across the four vectors, then two in-lane swaps (about 4 instructions per sum instead
// of 8 for four separate reductions).
void AddLaneSums4(float* dst, int count, __m512 a, __m512 b, __m512 c, __m512 d) {
  const Int16 lo256 = {0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23};
  const Int16 hi256 = {8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31};
  const Int16 even128 = {0, 1, 2, 3, 8, 9, 10, 11, 16, 17, 18, 19, 24, 25, 26, 27};
  const Int16 odd128 = {4, 5, 6, 7, 12, 13, 14, 15, 20, 21, 22, 23, 28, 29, 30, 31};
  const Int16 swap64 = {2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, 13};
  const Int16 swap32 = {1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14};
  const Int16 pick = {0, 4, 8, 12, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  // ab: a's two 256-bit halves summed in lanes 0-7, b's in 8-15; cd alike.
  const __m512 ab = _mm512_add_ps(Shuffle(a, b, lo256), Shuffle(a, b, hi256));
  const __m512 cd = _mm512_add_ps(Shuffle(c, d, lo256), Shuffle(c, d, hi256));
  // One 128-bit lane each for a, b, c, d, then the sums within the lanes.
  __m512 t = _mm512_add_ps(Shuffle(ab, cd, even128), Shuffle(ab, cd, odd128));
  t = _mm512_add_ps(t, Shuffle(t, swap64));
  t = _mm512_add_ps(t, Shuffle(t, swap32));
  const __mmask16 mask = TailMask(count);
  _mm512_mask_storeu_ps(dst, mask, _mm512_add_ps(_mm512_maskz_loadu_ps(mask, dst), Shuffle(t, pick)));
}

// dw[i, j] += sum over the block of dy[i, s] xt[j, s] for rows [i, i + R): R x O accumulators.
template <int O, int R>
void ProjectSmallBackwardRows(float* dw, const float* dy, const float* xt, int block, int i,
                              int batch, int s0, int len) {
  __m512 acc[R][O];
  #pragma GCC unroll 32
  for (int r = 0; r < R; ++r) {
    for (int j = 0; j < O; ++j) acc[r][j] = _mm512_setzero_ps();
  }
  for (int s = 0; s < len; s += 16) {
    const __mmask16 mask = TailMask(len - s);
    __m512 d[R];
    #pragma GCC unroll 32
    for (int r = 0; r < R; ++r) d[r] = _mm512_maskz_loadu_ps(mask, dy + int64_t{i + r} * batch + s0 + s);
    #pragma GCC unroll 32
    for (int j = 0; j < O; ++j) {
      const __m512 x = _mm512_load_ps(xt + j * block + s);
      #pragma GCC unroll 32
      for (int r = 0; r < R; ++r) acc[r][j] = _mm512_fmadd_ps(d[r], x, acc[r][j]);
    }
  }
  const __m512 zero = _mm512_setzero_ps();
  #pragma GCC unroll 32
  for (int r = 0; r < R; ++r) {
    float* row = dw + int64_t{i + r} * O;
    #pragma GCC unroll 32
    for (int j = 0; j < O; j += 4) {
      AddLaneSums4(row + j, std::min(4, O - j), acc[r][j], j + 1 < O ? acc[r][j + 1] : zero,
                   j + 2 < O ? acc[r][j + 2] : zero, j + 3 < O ? acc[r][j + 3] : zero);
    }
  }
}

// dw[i, j] += sum_s dy[i, s] obs[s, j], in blocks of 512 samples transposed on the stack; two
// rows at a time while 2 x O accumulators fit the 32 registers.
template <int O>
void ProjectSmallBackward(float* dw, const float* dy, const float* obs, int m, int batch) {
  constexpr int kBlock = 512, kStride = kBlock + 16, kRows = O <= 14 ? 2 : 1;
  alignas(64) float xt[O * kStride];  // rows apart from 2 KB multiples (L1 sets)
  for (int s0 = 0; s0 < batch; s0 += kBlock) {
    const int len = std::min(kBlock, batch - s0), padded = (len + 15) & ~15;
    TransposeBlock<O>(xt, kStride, obs, s0, len, padded);
    int i = 0;
    for (; i + kRows <= m; i += kRows) {
      ProjectSmallBackwardRows<O, kRows>(dw, dy, xt, kStride, i, batch, s0, len);
    }
    for (; i < m; ++i) ProjectSmallBackwardRows<O, 1>(dw, dy, xt, kStride, i, batch, s0, len);
  }
}

using SmallForward = void (*)(float*, const float*, const float*, const float*, int, int);
using SmallBackward = void (*)(float*, const float*, const float*, int, int);

template <size_t... I>
constexpr std::array<SmallForward, sizeof...(I)> ForwardTable(std::index_sequence<I...>) {
  return {&ProjectSmallForward<static_cast<int>(I) + 1>...};
}
template <size_t... I>
constexpr std::array<SmallBackward, sizeof...(I)> BackwardTable(std::index_sequence<I...>) {
  return {&ProjectSmallBackward<static_cast<int>(I) + 1>...};
}
// Entry o - 1 is the kernel for O = o.
constexpr auto kSmallForward = ForwardTable(std::make_index_sequence<kSmallObs>());
constexpr auto kSmallBackward = BackwardTable(std::make_index_sequence<kSmallObs>());
#endif

}  // namespace

void AddRowSums(float* db, const float* dy, int n, int batch) {
#if defined(__AVX512F__)
  // Widen 8 floats at a time to double, 4 accumulator chains: about 5x Eigen's cast().sum(),
  // which was 10-20% of a 256 x 256 backward at batch >= 1024.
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
  // dw += dy x^T
  Gemm(Trans::kNo, Trans::kYes, n, k, batch, 1.0f, dy, batch, x, batch, 1.0f, dw, k);
  if (db != nullptr) AddRowSums(db, dy, n, batch);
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
#if defined(__AVX512F__)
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
  // dw += dy obs
#if defined(__AVX512F__)
  if (o >= 1 && o <= kSmallObs && batch >= kSmallMinBatch) {
    kSmallBackward[o - 1](dw, dy, obs, m, batch);
  } else {
    Gemm(Trans::kNo, Trans::kNo, m, o, batch, 1.0f, dy, batch, obs, o, 1.0f, dw, o);
  }
#else
  Gemm(Trans::kNo, Trans::kNo, m, o, batch, 1.0f, dy, batch, obs, o, 1.0f, dw, o);
#endif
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
