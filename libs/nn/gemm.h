// Single-precision matrix multiply behind one switchable backend.
//
// Contract: Gemm() computes C = alpha * op(A) * op(B) + beta * C on column-major float
// memory, like cblas_sgemm. The backend is chosen at build time (CMake option
// SOFTARM_BLAS=openblas|eigen); both give results equal up to float rounding, not bit
// for bit, so determinism holds per build, not across backends. The eigen backend packs
// into a thread-local buffer that grows only when a larger shape first appears; OpenBLAS
// packs into its own preallocated buffers: neither allocates in a steady update loop. Blocks the
// calling thread (and, with OpenBLAS threads > 1, its worker pool) until done. Nothing here fails:
// shape errors are the caller's bug (checked by assert in debug builds).
#ifndef SOFTARM_LIBS_NN_GEMM_H_
#define SOFTARM_LIBS_NN_GEMM_H_

#include <cstdint>
#include <string>

namespace softarm::nn {

enum class Trans { kNo, kYes };

// m x n result, k the inner dimension; lda/ldb/ldc are the column strides of the stored
// (untransposed) matrices.
void Gemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc);

// "openblas" or "eigen".
const char* BlasBackendName();
// OpenBLAS's kernel family as it chose it at start-up (e.g. "Haswell", "Zen"); "n/a" for
// the eigen backend.
std::string BlasCoreName();
// Threads OpenBLAS may use; the learner runs beside environment workers on few cores, so
// callers usually pin this to 1. No-op on the eigen backend.
void SetBlasThreads(int threads);

// Floating-point operations (2*m*n*k per call) issued by Gemm() on this thread since it
// started; lets benchmarks count the work of an update instead of estimating it.
std::uint64_t GemmFlopsThisThread();

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_GEMM_H_
