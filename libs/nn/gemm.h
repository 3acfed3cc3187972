// Single-precision matrix multiply behind one interface, with fused epilogues and an
// optional bf16 input precision.
//
// Contract: Gemm() computes C = alpha * op(A) * op(B) + beta * C on column-major float
// memory, like cblas_sgemm; GemmEx() does the same and then applies an Epilogue to every
// element of C (bias, activation, or an activation derivative taken from a second
// matrix), which the packed kernel fuses into the store of each register tile.
//
// Kernels (SetGemmKernel(), process-wide; kAuto by default):
//  - kPacked: libs/nn/packed_gemm.h, this project's packed GEMM. Its micro-kernel is
//    chosen at run time from the CPU (AVX2+FMA 16x6 register tile where present, a
//    portable C++ tile elsewhere), so a binary built for any baseline runs everywhere.
//  - kReference: the build-time backend (CMake SOFTARM_BLAS=eigen|openblas), with the
//    epilogue as a separate pass; what the project used before the packed kernel.
//  - kAuto: per shape, where the CPU has AVX2+FMA: libs/nn/one_row_gemm.h for one row
//    of C (m = 1), kReference (Eigen) for matrix-vector products (n = 1) and k < 16,
//    which measured faster there, kPacked for the rest; kReference everywhere on a CPU
//    without AVX2+FMA.
// Precision::kBf16 rounds op(A) and op(B) to bf16 (libs/nn/bf16.h) and accumulates in
// fp32; it always runs on the packed path (the AVX512_BF16 kernel where the CPU has it,
// else an exact fp32 emulation of the same numerics, which is slower than fp32).
// All kernels give results equal up to float rounding, not bit for bit: determinism
// holds per build, CPU and kernel. Buffers are thread-local and grow only when a larger
// shape first appears: nothing allocates in a steady update loop. Blocks the calling
// thread (and, with OpenBLAS threads > 1, its pool). Nothing here fails: shape errors are
// the caller's bug (assert in debug builds).
#ifndef SOFTARM_LIBS_NN_GEMM_H_
#define SOFTARM_LIBS_NN_GEMM_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace softarm::nn {

enum class Trans { kNo, kYes };

enum class Precision { kFp32, kBf16 };

// Element-wise operation applied to C after alpha * op(A) op(B) + beta * C.
enum class EpilogueOp {
  kNone,
  kBias,      // c += bias[row]
  kBiasRelu,  // c = max(c + bias[row], 0)
  kBiasTanh,  // c = tanh(c + bias[row])
  kReluGrad,  // c = aux > 0 ? c : 0        (back-propagation through ReLU, aux = its output)
  kTanhGrad,  // c *= 1 - aux * aux         (through tanh, aux = its output)
};

struct Epilogue {
  EpilogueOp op = EpilogueOp::kNone;
  // m floats, for the kBias* ops.
  const float* bias = nullptr;
  // m x n column-major with column stride ld_aux, for the *Grad ops.
  const float* aux = nullptr;
  int ld_aux = 0;
};

enum class GemmKernel { kAuto, kPacked, kReference };

// m x n result, k the inner dimension; lda/ldb/ldc are the column strides of the stored
// (untransposed) matrices.
void Gemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc);
void GemmEx(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a, int lda,
            const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& epilogue,
            Precision precision = Precision::kFp32);

// The epilogue alone over an m x n block of C (the reference path's separate pass).
void ApplyEpilogue(const Epilogue& epilogue, float* c, int ldc, int m, int n);

// Process-wide kernel choice (benchmarks and tests compare kernels in one run); not
// meant to be switched while another thread multiplies.
void SetGemmKernel(GemmKernel kernel);
GemmKernel GetGemmKernel();
// The kernel named "auto", "packed" or "reference" (learner.gemm, `bench update --gemm`);
// nullopt for any other name.
std::optional<GemmKernel> ParseGemmKernel(std::string_view name);
// The fp32 kernel(s) Gemm() uses now, e.g. "packed_avx2_16x6", "eigen", or for kAuto
// "packed_avx2_16x6+one_row_avx2_for_m=1+eigen_for_k<16_or_n=1".
std::string GemmKernelName();

// "openblas" or "eigen": the reference backend of this build.
const char* BlasBackendName();
// OpenBLAS's kernel family as it chose it at start-up (e.g. "Haswell", "Zen"); "n/a" for
// the eigen backend.
std::string BlasCoreName();
// Threads OpenBLAS may use; the learner runs beside environment workers on few cores, so
// callers usually pin this to 1. No-op on the eigen backend.
void SetBlasThreads(int threads);

// Threads the packed GEMMs issued by the calling thread may use (1 by default). With
// more than 1, a packed product of at least kMinSplitFlops is split into column blocks
// of C that run at once on a SplitPool (libs/nn/split_pool.h) owned by this thread; each
// element of C is computed exactly as with 1 thread (same k blocking and order), so the
// results are bit-identical. Small and reference-kernel products stay on the caller.
// Setting it (re)creates the helpers, so call it once, before the update loop; threads
// must be in [1, kMaxGemmThreads]. The helpers spin briefly between products and then
// block (an idle learner costs nothing).
inline constexpr int kMaxGemmThreads = 16;
inline constexpr std::uint64_t kMinSplitFlops = 1'000'000;
void SetGemmThreads(int threads);
int GemmThreads();
// Products this thread has split over its GEMM threads since it started.
std::uint64_t GemmSplitsThisThread();

// Floating-point operations (2*m*n*k per call, unpadded) issued by Gemm() and GemmEx()
// on this thread since it started; lets benchmarks count the work of an update.
std::uint64_t GemmFlopsThisThread();

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_GEMM_H_
