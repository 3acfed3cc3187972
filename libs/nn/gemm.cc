#include "libs/nn/gemm.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <memory>

#include "libs/nn/cpu_features.h"
#include "libs/nn/one_row_gemm.h"
#include "libs/nn/packed_gemm.h"
#include "libs/nn/split_pool.h"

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
thread_local std::unique_ptr<SplitPool> gemm_pool;  // null: 1 thread
thread_local std::uint64_t gemm_splits = 0;

// One column block of C per part, as its own packed product.
struct SplitJob {
  Trans trans_a, trans_b;
  int m, n, k;
  float alpha;
  const float* a;
  int lda;
  const float* b;
  int ldb;
  float beta;
  float* c;
  int ldc;
  const Epilogue* epilogue;
  Precision precision;
  int parts;
};

void RunSplitPart(void* ctx, int part) {
  const SplitJob& j = *static_cast<const SplitJob*>(ctx);
  // Blocks of whole 6-column panels (the packed kernel's width), so no part pays for a
  // padded panel that one thread would not have had.
  constexpr int kPanel = 6;
  const int panels = (j.n + kPanel - 1) / kPanel;
  const int begin = panels * part / j.parts * kPanel;
  const int end = std::min(j.n, panels * (part + 1) / j.parts * kPanel);
  if (begin >= end) return;
  const std::ptrdiff_t col = begin;
  // Column `col` of op(B) is column col of B, or row col of B when B is transposed.
  const float* b = j.trans_b == Trans::kNo ? j.b + col * j.ldb : j.b + col;
  Epilogue ep = *j.epilogue;
  if (ep.aux != nullptr) ep.aux += col * ep.ld_aux;
  PackedGemm(j.trans_a, j.trans_b, j.m, end - begin, j.k, j.alpha, j.a, j.lda, b, j.ldb, j.beta,
             j.c + col * j.ldc, j.ldc, ep, j.precision);
}

std::atomic<GemmKernel> gemm_kernel{GemmKernel::kAuto};

bool CpuHasAvx2() { return CpuFeatures().avx2 && CpuFeatures().fma; }

// kAuto's choice per shape, from tests/nn/nn_gemm_peers_bench and the per-shape timings
// in docs/benchmarks.md: the one-row kernel for m = 1 (the critic's output layer), the
// packed kernel for the rest except matrix-vector products (n = 1) and very short inner
// dimensions (k < 16: the first layers, obs 9 / obs+action 15, and back-propagation
// through an output layer), where Eigen's kernels measured faster than a 16 x 6 tile
// that is mostly store (and than a short-k AVX2 kernel tried on 2026-12-18).
bool UseOneRow(int m) {
  return m == 1 && gemm_kernel.load(std::memory_order_relaxed) == GemmKernel::kAuto && CpuHasAvx2();
}

bool UsePacked(int m, int n, int k) {
  switch (gemm_kernel.load(std::memory_order_relaxed)) {
    case GemmKernel::kPacked:
      return true;
    case GemmKernel::kReference:
      return false;
    case GemmKernel::kAuto:
      break;
  }
  if (!CpuHasAvx2()) return false;
  return m > 1 && n > 1 && k >= 16;
}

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

// The build-time backend (Eigen or OpenBLAS), no epilogue.
void ReferenceGemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a,
                   int lda, const float* b, int ldb, float beta, float* c, int ldc) {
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

}  // namespace

void Gemm(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc) {
  GemmEx(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, Epilogue{});
}

void GemmEx(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a, int lda,
            const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& epilogue,
            Precision precision) {
  assert(m >= 0 && n >= 0 && k >= 0);
  const std::uint64_t flops = 2ull * static_cast<std::uint64_t>(m) * static_cast<std::uint64_t>(n) *
                              static_cast<std::uint64_t>(k);
  gemm_flops += flops;
  if (m == 0 || n == 0) return;
  if (precision == Precision::kFp32 && UseOneRow(m)) {
    OneRowGemm(trans_a, trans_b, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue);
    return;
  }
  if (precision == Precision::kBf16 || UsePacked(m, n, k)) {
    // Column blocks keep the kernel's choice of operand roles (it swaps A and B only for
    // m <= 8 with n > m, and every block is at least 2 panels, 12 columns, wide), hence
    // the same arithmetic.
    if (gemm_pool != nullptr && flops >= kMinSplitFlops && n >= 12 * gemm_pool->threads()) {
      SplitJob job{trans_a, trans_b, m,    n, k,   alpha,     a,         lda,
                   b,       ldb,     beta, c, ldc, &epilogue, precision, gemm_pool->threads()};
      gemm_pool->Run(job.parts, &RunSplitPart, &job);
      ++gemm_splits;
      return;
    }
    PackedGemm(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue, precision);
    return;
  }
  ReferenceGemm(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
  ApplyEpilogue(epilogue, c, ldc, m, n);
}

void ApplyEpilogue(const Epilogue& ep, float* c, int ldc, int m, int n) {
  if (ep.op == EpilogueOp::kNone) return;
  for (int j = 0; j < n; ++j) {
    float* col = c + static_cast<std::ptrdiff_t>(j) * ldc;
    const float* aux =
        ep.aux == nullptr ? nullptr : ep.aux + static_cast<std::ptrdiff_t>(j) * ep.ld_aux;
    switch (ep.op) {
      case EpilogueOp::kNone:
        break;
      case EpilogueOp::kBias:
        for (int i = 0; i < m; ++i) col[i] += ep.bias[i];
        break;
      case EpilogueOp::kBiasRelu:
        for (int i = 0; i < m; ++i) col[i] = std::max(col[i] + ep.bias[i], 0.0f);
        break;
      case EpilogueOp::kBiasTanh:
        for (int i = 0; i < m; ++i) col[i] = std::tanh(col[i] + ep.bias[i]);
        break;
      case EpilogueOp::kReluGrad:
        for (int i = 0; i < m; ++i) col[i] = aux[i] > 0.0f ? col[i] : 0.0f;
        break;
      case EpilogueOp::kTanhGrad:
        for (int i = 0; i < m; ++i) col[i] *= 1.0f - aux[i] * aux[i];
        break;
    }
  }
}

void SetGemmKernel(GemmKernel kernel) { gemm_kernel.store(kernel, std::memory_order_relaxed); }

GemmKernel GetGemmKernel() { return gemm_kernel.load(std::memory_order_relaxed); }

std::optional<GemmKernel> ParseGemmKernel(std::string_view name) {
  if (name == "auto") return GemmKernel::kAuto;
  if (name == "packed") return GemmKernel::kPacked;
  if (name == "reference") return GemmKernel::kReference;
  return std::nullopt;
}

std::string GemmKernelName() {
  switch (gemm_kernel.load(std::memory_order_relaxed)) {
    case GemmKernel::kPacked:
      return PackedKernelName(Precision::kFp32);
    case GemmKernel::kReference:
      return BlasBackendName();
    case GemmKernel::kAuto:
      break;
  }
  if (!CpuHasAvx2()) return BlasBackendName();
  return std::string(PackedKernelName(Precision::kFp32)) + "+one_row_avx2_for_m=1+" +
         BlasBackendName() + "_for_k<16_or_n=1";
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

void SetGemmThreads(int threads) {
  assert(threads >= 1 && threads <= kMaxGemmThreads);
  threads = std::clamp(threads, 1, kMaxGemmThreads);
  gemm_pool.reset();
  if (threads > 1) gemm_pool = std::make_unique<SplitPool>(threads);
}

int GemmThreads() { return gemm_pool == nullptr ? 1 : gemm_pool->threads(); }

std::uint64_t GemmSplitsThisThread() { return gemm_splits; }

}  // namespace softarm::nn
