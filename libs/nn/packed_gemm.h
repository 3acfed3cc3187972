// The project's packed GEMM (BLIS-style blocking: B packed into k x 6 column panels,
// A into 16 x k row panels, a 16 x 6 register tile accumulating over a k block), with the
// epilogue fused into the tile store. Used through nn::GemmEx() (libs/nn/gemm.h).
//
// Contract: PackedGemm() has GemmEx()'s semantics for any shape (edges are padded with
// zeros inside the packed panels, only valid elements of C are written). The
// micro-kernel is chosen once, at run time, from nn::CpuFeatures(): AVX2+FMA (8-wide,
// 12 accumulator registers, compiled with a target attribute so any -march baseline can
// carry it) or a portable C++ tile. Precision::kBf16 rounds A and B to bf16 while
// packing (an exact emulation of bf16-input, fp32-accumulate products), or runs the
// AVX512_BF16 kernel (vdpbf16ps, libs/nn/packed_gemm_bf16.h) when the CPU has it.
// Packing buffers are thread-local and only grow. Does not count FLOPs (GemmEx does).
#ifndef SOFTARM_LIBS_NN_PACKED_GEMM_H_
#define SOFTARM_LIBS_NN_PACKED_GEMM_H_

#include "libs/nn/gemm.h"

namespace softarm::nn {

void PackedGemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a,
                int lda, const float* b, int ldb, float beta, float* c, int ldc,
                const Epilogue& epilogue, Precision precision);

// "packed_avx2_16x6" or "packed_generic_16x6" (fp32); for bf16 "avx512bf16_32x8" or
// "bf16_emulated_<fp32 kernel>".
const char* PackedKernelName(Precision precision);

// For tests: forces the portable micro-kernel (true) or the detected one (false).
void ForcePortablePackedKernel(bool portable);

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_PACKED_GEMM_H_
