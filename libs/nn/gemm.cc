#include "libs/nn/gemm.h"

#include <cassert>

#if defined(SOFTARM_NN_USE_OPENBLAS)
#include <cblas.h>
#else
#include <Eigen/Core>
#include <algorithm>
#include <vector>
#endif

namespace softarm::nn {
namespace {

thread_local std::uint64_t gemm_flops = 0;

#if !defined(SOFTARM_NN_USE_OPENBLAS)
// Eigen's GEMM packs its operands into blocks that it allocates per product (on the
// heap beyond EIGEN_STACK_ALLOCATION_LIMIT, i.e. for every hidden layer here). This
// blocking makes the same size choice as Eigen's sequential products but packs into one
// thread-local buffer that only grows, so the update loop stops allocating once every
// shape has been seen (tests/rl/no_allocation_test.cc checks it).
class ReusedBlocking : public Eigen::internal::level3_blocking<float, float> {
 public:
  ReusedBlocking(Eigen::Index m, Eigen::Index n, Eigen::Index k) {
    this->m_mc = m;
    this->m_nc = n;
    this->m_kc = k;
    Eigen::internal::computeProductBlockingSizes<float, float, 1>(this->m_kc, this->m_mc,
                                                                  this->m_nc, Eigen::Index{1});
    constexpr std::size_t kAlign = 64 / sizeof(float);
    const auto size_a = static_cast<std::size_t>(this->m_kc * this->m_mc);
    const auto size_b = static_cast<std::size_t>(this->m_kc * this->m_nc);
    const std::size_t padded_a = (size_a + kAlign - 1) / kAlign * kAlign;
    thread_local std::vector<float> buffer;
    if (buffer.size() < padded_a + size_b + kAlign) buffer.resize(padded_a + size_b + kAlign);
    float* base = buffer.data();
    base += (kAlign - (reinterpret_cast<std::uintptr_t>(base) / sizeof(float)) % kAlign) % kAlign;
    this->m_blockA = base;
    this->m_blockB = base + padded_a;
  }
};

template <int LhsOrder, int RhsOrder>
void EigenGemm(int m, int n, int k, float alpha, const float* a, int lda, const float* b, int ldb,
               float* c, int ldc) {
  ReusedBlocking blocking(m, n, k);
  Eigen::internal::general_matrix_matrix_product<Eigen::Index, float, LhsOrder, false, float,
                                                 RhsOrder, false, Eigen::ColMajor, 1>::run(m, n, k,
                                                                                           a, lda,
                                                                                           b, ldb,
                                                                                           c, 1,
                                                                                           ldc,
                                                                                           alpha,
                                                                                           blocking,
                                                                                           nullptr);
}
#endif

}  // namespace

void Gemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc) {
  assert(m >= 0 && n >= 0 && k >= 0);
  gemm_flops += 2ull * static_cast<std::uint64_t>(m) * static_cast<std::uint64_t>(n) *
                static_cast<std::uint64_t>(k);
  if (m == 0 || n == 0) return;
#if defined(SOFTARM_NN_USE_OPENBLAS)
  cblas_sgemm(CblasColMajor, trans_a == Trans::kYes ? CblasTrans : CblasNoTrans,
              trans_b == Trans::kYes ? CblasTrans : CblasNoTrans, m, n, k, alpha, a, lda, b, ldb,
              beta, c, ldc);
#else
  Eigen::Map<Eigen::MatrixXf, 0, Eigen::OuterStride<> > cm(c, m, n, Eigen::OuterStride<>(ldc));
  if (beta == 0.0f) {
    cm.setZero();
  } else if (beta != 1.0f) {
    cm *= beta;
  }
  if (k == 0) return;
  // op(A) = A^T of a column-major A is A read as row-major with the same stride.
  constexpr int kCol = Eigen::ColMajor, kRow = Eigen::RowMajor;
  const bool ta = trans_a == Trans::kYes;
  const bool tb = trans_b == Trans::kYes;
  if (!ta && !tb) {
    EigenGemm<kCol, kCol>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
  } else if (ta && !tb) {
    EigenGemm<kRow, kCol>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
  } else if (!ta && tb) {
    EigenGemm<kCol, kRow>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
  } else {
    EigenGemm<kRow, kRow>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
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
