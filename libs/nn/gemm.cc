#include "libs/nn/gemm.h"

#include <cassert>

#if defined(SOFTARM_NN_USE_OPENBLAS)
#include <cblas.h>
#else
#include <Eigen/Core>
#endif

namespace softarm::nn {
namespace {

thread_local std::uint64_t gemm_flops = 0;

}  // namespace

void Gemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a,
          int lda, const float* b, int ldb, float beta, float* c, int ldc) {
  assert(m >= 0 && n >= 0 && k >= 0);
  gemm_flops += 2ull * static_cast<std::uint64_t>(m) * static_cast<std::uint64_t>(n) *
                static_cast<std::uint64_t>(k);
  if (m == 0 || n == 0) return;
#if defined(SOFTARM_NN_USE_OPENBLAS)
  cblas_sgemm(CblasColMajor, trans_a == Trans::kYes ? CblasTrans : CblasNoTrans,
              trans_b == Trans::kYes ? CblasTrans : CblasNoTrans, m, n, k, alpha, a, lda, b,
              ldb, beta, c, ldc);
#else
  using Stride = Eigen::OuterStride<>;
  using ConstMap = Eigen::Map<const Eigen::MatrixXf, 0, Stride>;
  Eigen::Map<Eigen::MatrixXf, 0, Stride> cm(c, m, n, Stride(ldc));
  if (beta == 0.0f) {
    cm.setZero();
  } else if (beta != 1.0f) {
    cm *= beta;
  }
  if (k == 0) return;
  const bool ta = trans_a == Trans::kYes;
  const bool tb = trans_b == Trans::kYes;
  ConstMap am(a, ta ? k : m, ta ? m : k, Stride(lda));
  ConstMap bm(b, tb ? n : k, tb ? k : n, Stride(ldb));
  // Four spelled-out cases so that Eigen sees plain products and picks its GEMM kernel
  // without temporaries.
  if (!ta && !tb) {
    cm.noalias() += alpha * am * bm;
  } else if (ta && !tb) {
    cm.noalias() += alpha * am.transpose() * bm;
  } else if (!ta && tb) {
    cm.noalias() += alpha * am * bm.transpose();
  } else {
    cm.noalias() += alpha * am.transpose() * bm.transpose();
  }
#endif
}

const char* BlasBackendName() {
#if defined(SOFTARM_NN_USE_OPENBLAS)
  return "openblas";
#else
  return "eigen";
#endif
}

std::string BlasCoreName() {
#if defined(SOFTARM_NN_USE_OPENBLAS)
  const char* name = openblas_get_corename();
  return name != nullptr ? std::string(name) : std::string("unknown");
#else
  return "n/a";
#endif
}

void SetBlasThreads(int threads) {
#if defined(SOFTARM_NN_USE_OPENBLAS)
  openblas_set_num_threads(threads < 1 ? 1 : threads);
#else
  (void)threads;
#endif
}

std::uint64_t GemmFlopsThisThread() { return gemm_flops; }

}  // namespace softarm::nn
