#include "kernels/dense.h"

#include <Eigen/Core>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "kernels/gemm.h"

namespace bsac::kernels {
namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<RowMatrix>;
using ConstVectorMap = Eigen::Map<const Eigen::VectorXf>;

// y[N x B] = b broadcast along rows (or zero): the GEMM then accumulates into it.
void InitWithBias(float* y, const float* b, int n, int batch) {
  MatrixMap ym(y, n, batch);
  if (b != nullptr) {
    ym.colwise() = ConstVectorMap(b, n);
  } else {
    ym.setZero();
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
  InitWithBias(y, b, m, batch);
  // y += w obs^T
  Gemm(Trans::kNo, Trans::kYes, m, batch, o, 1.0f, w, o, obs, o, 1.0f, y, batch);
}

void StateProjectionBackward(float* dw, float* db, const float* dy, const float* obs, int m,
                             int o, int batch) {
  // dw += dy obs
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
