// The project's packed GEMM (BLIS-style blocking: B packed into k x nr column panels,
// A into mr x k row panels, an mr x nr register tile accumulating over a k block), with
// the epilogue fused into the tile store. Used through nn::GemmEx() (libs/nn/gemm.h).
//
// Contract: PackedGemm() and PackedGemmOn() have GemmEx()'s semantics for any shape
// (edges are padded with zeros inside the packed panels, only valid elements of C are
// written). Three fp32 micro-kernel families (PackedIsa), each compiled with a target
// attribute so any -march baseline can carry them and chosen at run time:
//  - kAvx512: 32 x 12 tile (24 zmm accumulators), masked edge stores, AVX-512F;
//  - kAvx2: 16 x 6 tile (12 ymm accumulators), AVX2+FMA;
//  - kPortable: the 16 x 6 tile in plain C++.
// PackedGemm() runs the widest family the CPU has; PackedGemmOn() a given one, which
// the caller must have checked with PackedIsaAvailable() (running one the CPU lacks is
// a broken precondition: it would execute illegal instructions). Each family gives the
// same bits for the same product every time (the k blocking and FMA order per element
// are fixed), but families differ from each other by fp32 rounding.
// Precision::kBf16 rounds A and B to bf16 while packing (an exact emulation of
// bf16-input, fp32-accumulate products on the 16 x 6 tile), or runs the AVX512_BF16
// kernel (vdpbf16ps, libs/nn/packed_gemm_bf16.h) when the CPU has it.
// Packing buffers are thread-local and only grow. Does not count FLOPs (GemmEx does).
#ifndef SOFTARM_LIBS_NN_PACKED_GEMM_H_
#define SOFTARM_LIBS_NN_PACKED_GEMM_H_

#include <optional>

#include "libs/nn/gemm.h"

namespace softarm::nn {

enum class PackedIsa { kPortable, kAvx2, kAvx512 };

// Whether this CPU can run the family (kPortable: always).
bool PackedIsaAvailable(PackedIsa isa);
// The family PackedGemm() runs: the widest available, or the forced one.
PackedIsa DefaultPackedIsa();
// "packed_generic_16x6", "packed_avx2_16x6" or "packed_avx512_32x12".
const char* PackedIsaName(PackedIsa isa);
// The tile's column count: a product split into column blocks of whole panels of this
// width computes every element of C exactly as the whole product does.
int PackedPanelColumns(PackedIsa isa);

void PackedGemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a,
                int lda, const float* b, int ldb, float beta, float* c, int ldc,
                const Epilogue& epilogue, Precision precision);
// fp32 on one family.
void PackedGemmOn(PackedIsa isa, Trans trans_a, Trans trans_b, int m, int n, int k, float alpha,
                  const float* a, int lda, const float* b, int ldb, float beta, float* c, int ldc,
                  const Epilogue& epilogue);

// The fp32 name of DefaultPackedIsa(); for bf16 "avx512bf16_32x8" or
// "bf16_emulated_<fp32 kernel>".
const char* PackedKernelName(Precision precision);

// For tests: makes PackedGemm() run `isa` (which must be available), or the detected
// widest family again (nullopt). Forcing anything but kAvx512 also sends bf16 to the
// emulation on that family.
void ForcePackedIsa(std::optional<PackedIsa> isa);

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_PACKED_GEMM_H_
