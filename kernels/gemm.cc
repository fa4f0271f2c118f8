#include "kernels/gemm.h"

#include <cblas.h>

#include <mutex>

namespace bsac::kernels {
namespace {

void EnsureSingleThreaded() {
  static std::once_flag once;
  std::call_once(once, [] { openblas_set_num_threads(1); });
}

CBLAS_TRANSPOSE ToCblas(Trans t) { return t == Trans::kYes ? CblasTrans : CblasNoTrans; }

}  // namespace

void Gemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a,
          int lda, const float* b, int ldb, float beta, float* c, int ldc) {
  if (m == 0 || n == 0) return;
  EnsureSingleThreaded();
  if (n == 1) {
    // A matrix-vector product: SGEMV avoids SGEMM's packing overhead at batch 1.
    const int rows = trans_a == Trans::kNo ? m : k;
    const int cols = trans_a == Trans::kNo ? k : m;
    cblas_sgemv(CblasRowMajor, ToCblas(trans_a), rows, cols, alpha, a, lda, b,
                trans_b == Trans::kNo ? ldb : 1, beta, c, ldc);
    return;
  }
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

const char* BlasCoreName() { return openblas_get_corename(); }

}  // namespace bsac::kernels
