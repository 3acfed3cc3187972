// GEMM peers for the benchmark of tests/nn/gemm_peers_bench.cc: one column-major sgemm
// signature over each library Debian ships (OpenBLAS, BLIS, oneDNN) beside the project's
// own kernels, so they can be timed on the same shapes in the same run.
//
// Contract: each function computes C = alpha op(A) op(B) + beta C (column-major, like
// cblas_sgemm) on one thread. BLIS is loaded with dlopen(RTLD_LOCAL) because it exports
// cblas_sgemm/sgemm_ too, which would otherwise collide with OpenBLAS in one process;
// BlisAvailable() is false when libblis.so.4 cannot be loaded. oneDNN's dnnl_sgemm is
// row-major; the wrapper computes C^T = op(B)^T op(A)^T. SetPeerThreads(1) pins OpenBLAS,
// BLIS and OpenMP (oneDNN's runtime) to one thread.
#ifndef SOFTARM_TESTS_NN_GEMM_PEERS_H_
#define SOFTARM_TESTS_NN_GEMM_PEERS_H_

#include "libs/nn/gemm.h"

namespace softarm::nn::peers {

using GemmFn = void (*)(Trans, Trans, int, int, int, float, const float*, int, const float*, int,
                        float, float*, int);

void OpenBlasGemm(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
                  const float* b, int ldb, float beta, float* c, int ldc);
bool BlisAvailable();
void BlisGemm(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
              const float* b, int ldb, float beta, float* c, int ldc);
void OneDnnGemm(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
                const float* b, int ldb, float beta, float* c, int ldc);
void SetPeerThreads(int threads);

}  // namespace softarm::nn::peers

#endif  // SOFTARM_TESTS_NN_GEMM_PEERS_H_
