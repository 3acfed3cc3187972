// The AVX512_BF16 GEMM behind Precision::kBf16 (vdpbf16ps: pairs of bf16 products summed
// into fp32 lanes), a 32 x 12 register tile over k pairs. Compiled with target attributes
// into every build; only called when nn::CpuFeatures().avx512bf16 is true.
//
// Contract: PackedGemmBf16Avx512() has PackedGemm()'s semantics with both inputs rounded
// to bf16 (round to nearest even while packing, with vcvtneps2bf16, which also flushes
// denormal inputs to zero; odd k padded with a zero pair), fp32 accumulation, and the
// epilogue fused into each tile's store (the scalar store for tanh and for the
// transposed products of few rows). Packing buffers are thread-local and only grow.
// Calling it on a CPU without AVX512_BF16 is undefined (SIGILL): callers check first.
#ifndef SOFTARM_LIBS_NN_PACKED_GEMM_BF16_H_
#define SOFTARM_LIBS_NN_PACKED_GEMM_BF16_H_

#include "libs/nn/gemm.h"

namespace softarm::nn {

void PackedGemmBf16Avx512(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha,
                          const float* a, int lda, const float* b, int ldb, float beta, float* c,
                          int ldc, const Epilogue& epilogue);

// "avx512bf16_32x12".
const char* PackedBf16KernelName();

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_PACKED_GEMM_BF16_H_
