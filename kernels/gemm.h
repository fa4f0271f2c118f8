// Matrix products for the kernels: C = alpha * op(A) op(B) + beta * C on row-major float32.
//
// The fast path is OpenBLAS's single-threaded SGEMM (our oneTBB shards provide the threads);
// GemmReference is the plain triple loop it is tested against. Safe to call from several threads
// at once (the tests check it).
#pragma once

#include <cstdint>

#include "kernels/types.h"

namespace bsac::kernels {

using kernel_types::Trans;

// C[M x N] = alpha * op(A)[M x K] * op(B)[K x N] + beta * C, all row-major with leading
// dimensions lda, ldb, ldc (elements between rows). op(X) = X or X^T.
void Gemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a,
          int lda, const float* b, int ldb, float beta, float* c, int ldc);

// The same in plain loops, accumulating in double: the reference for tests.
void GemmReference(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha,
                   const float* a, int lda, const float* b, int ldb, float beta, float* c,
                   int ldc);

// True when the batch-1 product (N = 1, op(A) = A, contiguous x) gives every row of C the same
// bits whichever rows [r0, r1) of A a call covers, for r0 a multiple of 16 and r1 a multiple
// of 16 or the last row of the whole product: our AVX-512 and AVX2 paths (rows alone or in
// aligned groups of 4 or 8; rows after the last whole group are summed in another order), not
// cblas_sgemv. Lets a forward split one layer's rows over threads and stay bit-identical.
bool BatchOneRowsAreIndependent();

// The batch-1 product does not read the weights of trailing zero inputs, in whole blocks of
// this many inputs (16 on AVX-512, 32 on AVX2; 0: it reads them all, as cblas_sgemv does).
int BatchOneZeroGranule();

// Name of the BLAS core OpenBLAS selected (e.g. "SkylakeX", "Haswell"), for benchmark labels.
const char* BlasCoreName();

}  // namespace bsac::kernels
