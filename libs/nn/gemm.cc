#include "libs/nn/gemm.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "libs/nn/cpu_features.h"
#include "libs/nn/kernel_selector.h"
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
  PackedIsa isa;
  int panel;
  int parts;
};

void RunSplitPart(void* ctx, int part) {
  const SplitJob& j = *static_cast<const SplitJob*>(ctx);
  // Blocks of whole panels (the packed kernel's width), so no part pays for a padded
  // panel that one thread would not have had.
  const int panels = (j.n + j.panel - 1) / j.panel;
  const int begin = panels * part / j.parts * j.panel;
  const int end = std::min(j.n, panels * (part + 1) / j.parts * j.panel);
  if (begin >= end) return;
  const std::ptrdiff_t col = begin;
  // Column `col` of op(B) is column col of B, or row col of B when B is transposed.
  const float* b = j.trans_b == Trans::kNo ? j.b + col * j.ldb : j.b + col;
  Epilogue ep = *j.epilogue;
  if (ep.aux != nullptr) ep.aux += col * ep.ld_aux;
  if (j.precision == Precision::kBf16) {
    PackedGemm(j.trans_a, j.trans_b, j.m, end - begin, j.k, j.alpha, j.a, j.lda, b, j.ldb, j.beta,
               j.c + col * j.ldc, j.ldc, ep, j.precision);
  } else {
    PackedGemmOn(j.isa, j.trans_a, j.trans_b, j.m, end - begin, j.k, j.alpha, j.a, j.lda, b, j.ldb,
                 j.beta, j.c + col * j.ldc, j.ldc, ep);
  }
}

std::atomic<GemmKernel> gemm_kernel{GemmKernel::kAuto};

bool CpuHasAvx2() { return CpuFeatures().avx2 && CpuFeatures().fma; }

PackedIsa IsaOf(GemmChoice choice) {
  switch (choice) {
    case GemmChoice::kPackedAvx512:
      return PackedIsa::kAvx512;
    case GemmChoice::kPackedAvx2:
      return PackedIsa::kAvx2;
    default:
      return PackedIsa::kPortable;
  }
}

GemmChoice ChoiceOf(PackedIsa isa) {
  switch (isa) {
    case PackedIsa::kAvx512:
      return GemmChoice::kPackedAvx512;
    case PackedIsa::kAvx2:
      return GemmChoice::kPackedAvx2;
    case PackedIsa::kPortable:
      break;
  }
  return GemmChoice::kPackedGeneric;
}

// The fixed rule (kAuto without tuning), from tests/nn/nn_gemm_peers_bench and the
// per-shape timings in docs/benchmarks.md (Zen 2): the one-row kernel for m = 1 (the
// critic's output layer), Eigen for matrix-vector products (n = 1) and very short inner
// dimensions (k < 16: the first layers, and back-propagation through an output layer),
// where a tile that is mostly store measured slower, the widest packed family for the
// rest.
GemmChoice FixedChoice(int m, int n, int k) {
  if (!CpuHasAvx2()) return GemmChoice::kReference;
  if (m == 1) return GemmChoice::kOneRow;
  if (n == 1 || k < 16) return GemmChoice::kReference;
  return ChoiceOf(DefaultPackedIsa());
}

// The measured plan (kAuto with tuning).
struct Plan {
  std::mutex mu;
  GemmTuning tuning;
  std::vector<GemmPlanEntry> entries;
  double seconds_spent = 0.0;
};

Plan& ThePlan() {
  static Plan* plan = new Plan();  // never destroyed: GEMMs may run during exit
  return *plan;
}

std::atomic<bool> tuning_enabled{false};

const GemmPlanEntry* Find(const std::vector<GemmPlanEntry>& entries, const GemmShape& shape) {
  for (const GemmPlanEntry& e : entries) {
    if (e.shape == shape) return &e;
  }
  return nullptr;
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

namespace {

// One fp32 (or, for the packed choices, bf16) product on `choice`, split over this
// thread's GEMM threads where that pays.
void RunChoice(GemmChoice choice, Trans trans_a, Trans trans_b, int m, int n, int k, float alpha,
               const float* a, int lda, const float* b, int ldb, float beta, float* c, int ldc,
               const Epilogue& epilogue, Precision precision, std::uint64_t flops) {
  switch (choice) {
    case GemmChoice::kOneRow:
      OneRowGemm(trans_a, trans_b, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue);
      return;
    case GemmChoice::kReference:
      ReferenceGemm(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
      ApplyEpilogue(epilogue, c, ldc, m, n);
      return;
    case GemmChoice::kPackedGeneric:
    case GemmChoice::kPackedAvx2:
    case GemmChoice::kPackedAvx512:
      break;
  }
  const PackedIsa isa = IsaOf(choice);
  // Column blocks of at least 2 whole panels keep the kernel's choice of operand roles
  // (it swaps A and B only for m <= 8 with n > m), hence the same arithmetic.
  const int panel = precision == Precision::kBf16 ? 12 : PackedPanelColumns(isa);
  if (gemm_pool != nullptr && flops >= kMinSplitFlops && n >= 2 * panel * gemm_pool->threads()) {
    SplitJob job{trans_a, trans_b, m, n,   k,         alpha,     a,   lda,   b,
                 ldb,     beta,    c, ldc, &epilogue, precision, isa, panel, gemm_pool->threads()};
    gemm_pool->Run(job.parts, &RunSplitPart, &job);
    ++gemm_splits;
    return;
  }
  if (precision == Precision::kBf16) {
    PackedGemm(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue, precision);
  } else {
    PackedGemmOn(isa, trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue);
  }
}

// Every choice this CPU can run for the shape, the fixed rule's first.
std::vector<GemmChoice> Candidates(int m, int n, int k) {
  std::vector<GemmChoice> out{FixedChoice(m, n, k)};
  for (GemmChoice c : {GemmChoice::kPackedAvx512, GemmChoice::kPackedAvx2, GemmChoice::kOneRow,
                       GemmChoice::kReference}) {
    if (c != out.front() && GemmChoiceAvailable(c, m)) out.push_back(c);
  }
  return out;
}

// Times the candidates on this product's operands into a scratch copy of C; the caller
// then runs the winner on C itself.
GemmPlanEntry Tune(const GemmShape& shape, float alpha, const float* a, const float* b, float beta,
                   const float* c, const Epilogue& epilogue, std::uint64_t flops,
                   double shape_seconds) {
  GemmPlanEntry entry;
  entry.shape = shape;
  entry.measured = true;
  const std::vector<GemmChoice> candidates = Candidates(shape.m, shape.n, shape.k);
  thread_local std::vector<float> scratch;
  const std::size_t c_floats =
      static_cast<std::size_t>(shape.ldc) * static_cast<std::size_t>(shape.n - 1) +
      static_cast<std::size_t>(shape.m);
  if (scratch.size() < c_floats) scratch.resize(c_floats);
  SelectOptions options;
  options.max_seconds = shape_seconds;
  const Selection s = SelectFastest(
      static_cast<int>(candidates.size()),
      [&](int) {
        if (beta != 0.0f) std::copy(c, c + c_floats, scratch.begin());
      },
      [&](int i) {
        RunChoice(candidates[static_cast<std::size_t>(i)], shape.trans_a, shape.trans_b, shape.m,
                  shape.n, shape.k, alpha, a, shape.lda, b, shape.ldb, beta, scratch.data(),
                  shape.ldc, epilogue, Precision::kFp32, flops);
      },
      options);
  entry.choice = candidates[static_cast<std::size_t>(s.winner)];
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    entry.seconds.emplace_back(candidates[i], s.best_seconds[i]);
  }
  return entry;
}

// The plan's choice for a kAuto fp32 product, tuning it first if it is new and the
// budget allows.
GemmChoice PlannedChoice(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha,
                         const float* a, int lda, const float* b, int ldb, float beta,
                         const float* c, int ldc, const Epilogue& epilogue, std::uint64_t flops) {
  const GemmShape shape{trans_a, trans_b, m, n, k, lda, ldb, ldc};
  Plan& plan = ThePlan();
  double shape_seconds = 0.0;
  {
    std::lock_guard<std::mutex> lock(plan.mu);
    if (const GemmPlanEntry* e = Find(plan.entries, shape)) return e->choice;
    if (plan.seconds_spent >= plan.tuning.budget_seconds) {
      GemmPlanEntry fixed;
      fixed.shape = shape;
      fixed.choice = FixedChoice(m, n, k);
      plan.entries.push_back(fixed);
      return fixed.choice;
    }
    shape_seconds =
        std::min(plan.tuning.shape_seconds, plan.tuning.budget_seconds - plan.seconds_spent);
  }
  const auto t0 = std::chrono::steady_clock::now();
  GemmPlanEntry entry = Tune(shape, alpha, a, b, beta, c, epilogue, flops, shape_seconds);
  const double spent = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard<std::mutex> lock(plan.mu);
  plan.seconds_spent += spent;
  // Another thread may have decided the same shape meanwhile: one choice per shape.
  if (const GemmPlanEntry* e = Find(plan.entries, shape)) return e->choice;
  plan.entries.push_back(std::move(entry));
  return plan.entries.back().choice;
}

GemmChoice ChoiceFor(int m, int n, int k) {
  switch (gemm_kernel.load(std::memory_order_relaxed)) {
    case GemmKernel::kPacked:
      return ChoiceOf(DefaultPackedIsa());
    case GemmKernel::kPackedAvx2:
      return GemmChoice::kPackedAvx2;
    case GemmKernel::kPackedAvx512:
      return GemmChoice::kPackedAvx512;
    case GemmKernel::kReference:
      return GemmChoice::kReference;
    case GemmKernel::kAuto:
      break;
  }
  return FixedChoice(m, n, k);
}

}  // namespace

void GemmEx(Trans trans_a, Trans trans_b, int m, int n, int k, float alpha, const float* a, int lda,
            const float* b, int ldb, float beta, float* c, int ldc, const Epilogue& epilogue,
            Precision precision) {
  assert(m >= 0 && n >= 0 && k >= 0);
  const std::uint64_t flops = 2ull * static_cast<std::uint64_t>(m) * static_cast<std::uint64_t>(n) *
                              static_cast<std::uint64_t>(k);
  gemm_flops += flops;
  if (m == 0 || n == 0) return;
  if (precision == Precision::kBf16) {
    RunChoice(ChoiceOf(DefaultPackedIsa()), trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta,
              c, ldc, epilogue, precision, flops);
    return;
  }
  GemmChoice choice;
  if (gemm_kernel.load(std::memory_order_relaxed) == GemmKernel::kAuto &&
      tuning_enabled.load(std::memory_order_relaxed) && k > 0) {
    choice = PlannedChoice(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue,
                           flops);
  } else {
    choice = ChoiceFor(m, n, k);
  }
  if (!GemmChoiceAvailable(choice, m)) choice = GemmChoice::kReference;
  RunChoice(choice, trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, epilogue,
            precision, flops);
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
  if (name == "packed_avx2") return GemmKernel::kPackedAvx2;
  if (name == "packed_avx512") return GemmKernel::kPackedAvx512;
  if (name == "reference") return GemmKernel::kReference;
  return std::nullopt;
}

bool GemmKernelAvailable(GemmKernel kernel) {
  switch (kernel) {
    case GemmKernel::kPackedAvx2:
      return PackedIsaAvailable(PackedIsa::kAvx2);
    case GemmKernel::kPackedAvx512:
      return PackedIsaAvailable(PackedIsa::kAvx512);
    default:
      return true;
  }
}

std::string GemmKernelName() {
  switch (gemm_kernel.load(std::memory_order_relaxed)) {
    case GemmKernel::kPacked:
      return PackedKernelName(Precision::kFp32);
    case GemmKernel::kPackedAvx2:
      return PackedIsaName(PackedIsa::kAvx2);
    case GemmKernel::kPackedAvx512:
      return PackedIsaName(PackedIsa::kAvx512);
    case GemmKernel::kReference:
      return BlasBackendName();
    case GemmKernel::kAuto:
      break;
  }
  if (tuning_enabled.load(std::memory_order_relaxed)) return "measured_per_shape";
  if (!CpuHasAvx2()) return BlasBackendName();
  return std::string(PackedKernelName(Precision::kFp32)) + "+one_row_avx2_for_m=1+" +
         BlasBackendName() + "_for_k<16_or_n=1";
}

const char* GemmChoiceName(GemmChoice choice) {
  switch (choice) {
    case GemmChoice::kReference:
      return "reference";
    case GemmChoice::kOneRow:
      return "one_row_avx2";
    case GemmChoice::kPackedGeneric:
      return PackedIsaName(PackedIsa::kPortable);
    case GemmChoice::kPackedAvx2:
      return PackedIsaName(PackedIsa::kAvx2);
    case GemmChoice::kPackedAvx512:
      return PackedIsaName(PackedIsa::kAvx512);
  }
  return "reference";
}

std::optional<GemmChoice> ParseGemmChoice(std::string_view name) {
  for (GemmChoice c : {GemmChoice::kReference, GemmChoice::kOneRow, GemmChoice::kPackedGeneric,
                       GemmChoice::kPackedAvx2, GemmChoice::kPackedAvx512}) {
    if (name == GemmChoiceName(c)) return c;
  }
  return std::nullopt;
}

bool GemmChoiceAvailable(GemmChoice choice, int m) {
  switch (choice) {
    case GemmChoice::kReference:
    case GemmChoice::kPackedGeneric:
      return true;
    case GemmChoice::kOneRow:
      return m == 1 && CpuHasAvx2();
    case GemmChoice::kPackedAvx2:
      return PackedIsaAvailable(PackedIsa::kAvx2);
    case GemmChoice::kPackedAvx512:
      return PackedIsaAvailable(PackedIsa::kAvx512);
  }
  return false;
}

std::string GemmShapeName(const GemmShape& shape) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%c%c_%dx%dx%d", shape.trans_a == Trans::kYes ? 't' : 'n',
                shape.trans_b == Trans::kYes ? 't' : 'n', shape.m, shape.n, shape.k);
  return buf;
}

void SetGemmTuning(const GemmTuning& tuning) {
  Plan& plan = ThePlan();
  std::lock_guard<std::mutex> lock(plan.mu);
  plan.tuning = tuning;
  tuning_enabled.store(tuning.enabled, std::memory_order_relaxed);
}

GemmTuning GetGemmTuning() {
  Plan& plan = ThePlan();
  std::lock_guard<std::mutex> lock(plan.mu);
  return plan.tuning;
}

std::vector<GemmPlanEntry> GemmPlan() {
  Plan& plan = ThePlan();
  std::lock_guard<std::mutex> lock(plan.mu);
  return plan.entries;
}

int LoadGemmPlan(const std::vector<GemmPlanEntry>& entries) {
  Plan& plan = ThePlan();
  std::lock_guard<std::mutex> lock(plan.mu);
  int taken = 0;
  for (const GemmPlanEntry& e : entries) {
    const GemmShape& s = e.shape;
    if (s.m <= 0 || s.n <= 0 || s.k <= 0 || s.lda <= 0 || s.ldb <= 0 || s.ldc < s.m) continue;
    if (!GemmChoiceAvailable(e.choice, s.m)) continue;
    if (Find(plan.entries, s) != nullptr) continue;
    plan.entries.push_back(e);
    ++taken;
  }
  return taken;
}

void ClearGemmPlan() {
  Plan& plan = ThePlan();
  std::lock_guard<std::mutex> lock(plan.mu);
  plan.entries.clear();
  plan.seconds_spent = 0.0;
}

double GemmTuningSeconds() {
  Plan& plan = ThePlan();
  std::lock_guard<std::mutex> lock(plan.mu);
  return plan.seconds_spent;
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
