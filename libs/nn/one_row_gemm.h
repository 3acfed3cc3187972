// An AVX2+FMA kernel for products with one row of C (m = 1): a critic's output layer
// q = w^T X and its weight gradient dW = delta X^T. A 16 x 6 packed tile
// (libs/nn/packed_gemm.h) would fill 1 of its 16 rows, and Eigen's blocked GEMM packs
// both operands for them; this reads each element of op(B) once, straight from where it
// lies (dot products down contiguous columns, or sums of contiguous rows), and applies
// the epilogue as each element of C is written.
//
// Contract: OneRowGemm() has GemmEx()'s semantics (libs/nn/gemm.h) in fp32 for m = 1
// and any n, k >= 0; it must only be called where the CPU has AVX2 and FMA
// (nn::CpuFeatures()). Results equal a double-precision product up to fp32 rounding of
// the sums, not Eigen bit for bit. An A row with a stride other than 1 is copied into a
// thread-local buffer that only grows; nothing else allocates. Does not count FLOPs
// (GemmEx does). Blocks only the calling thread; nothing fails.
#ifndef SOFTARM_LIBS_NN_ONE_ROW_GEMM_H_
#define SOFTARM_LIBS_NN_ONE_ROW_GEMM_H_

#include "libs/nn/gemm.h"

namespace softarm::nn {

void OneRowGemm(Trans trans_a, Trans trans_b, int n, int k, float alpha, const float* a, int lda,
                const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& epilogue);

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_ONE_ROW_GEMM_H_
