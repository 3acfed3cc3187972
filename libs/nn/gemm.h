// Single-precision matrix multiply behind one interface, with fused epilogues and an
// optional bf16 input precision.
//
// Contract: Gemm() computes C = alpha * op(A) * op(B) + beta * C on column-major float
// memory, like cblas_sgemm; GemmEx() does the same and then applies an Epilogue to every
// element of C (bias, activation, or an activation derivative taken from a second
// matrix), which the packed kernel fuses into the store of each register tile.
//
// Kernels (SetGemmKernel(), process-wide; kAuto by default):
//  - kPacked: libs/nn/packed_gemm.h, this project's packed GEMM on the widest
//    micro-kernel family the CPU has (AVX-512 32x12, AVX2+FMA 16x6, or a portable C++
//    tile), chosen at run time, so a binary built for any baseline runs everywhere;
//    kPackedAvx2 and kPackedAvx512 force one family (the CPU must have it).
//  - kReference: the build-time backend (CMake SOFTARM_BLAS=eigen|openblas), with the
//    epilogue as a separate pass; what the project used before the packed kernel.
//  - kAuto: one GemmChoice per shape. With tuning on (SetGemmTuning(), the learner and
//    `bench update`), the first product of each shape times every choice the CPU can run
//    on that product's own operands (libs/nn/kernel_selector.h) and keeps the fastest for
//    every later product of that shape, within a budget for the whole process; the
//    choices can be read (GemmPlan()) and loaded again (LoadGemmPlan()) so a restart need
//    not repeat them. Without tuning, or once the budget is spent, a fixed rule: the
//    one-row kernel for m = 1, kReference for n = 1 and k < 16, the widest packed family
//    for the rest (kReference on a CPU without AVX2+FMA).
// Precision::kBf16 rounds op(A) and op(B) to bf16 (libs/nn/bf16.h) and accumulates in
// fp32; it always runs on the packed path (the AVX512_BF16 kernel where the CPU has it,
// else an exact fp32 emulation of the same numerics, which is slower than fp32).
// All kernels give results equal up to float rounding, not bit for bit: determinism
// holds per build, CPU and kernel, and a shape's choice never changes within a process
// once made, so its products are bit-reproducible within a run. Buffers are thread-local and grow
// only when a larger shape first appears: nothing allocates in a steady update loop. Blocks the
// calling thread (and, with OpenBLAS threads > 1, its pool; tuning a new shape blocks it for up to
// GemmTuning::shape_seconds). Nothing here fails: shape errors are the caller's bug (assert in
// debug builds).
#ifndef SOFTARM_LIBS_NN_GEMM_H_
#define SOFTARM_LIBS_NN_GEMM_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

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

enum class GemmKernel { kAuto, kPacked, kPackedAvx2, kPackedAvx512, kReference };

// What one fp32 product runs on.
enum class GemmChoice : std::uint8_t {
  kReference,      // the build's backend (eigen or openblas)
  kOneRow,         // libs/nn/one_row_gemm.h, m = 1 only, AVX2+FMA
  kPackedGeneric,  // packed, portable 16x6 tile
  kPackedAvx2,     // packed, AVX2+FMA 16x6
  kPackedAvx512,   // packed, AVX-512 32x12
};
// "reference", "one_row_avx2", "packed_generic_16x6", "packed_avx2_16x6",
// "packed_avx512_32x12".
const char* GemmChoiceName(GemmChoice choice);
std::optional<GemmChoice> ParseGemmChoice(std::string_view name);
// Whether this CPU can run `choice` for a product with m rows.
bool GemmChoiceAvailable(GemmChoice choice, int m);

// A product's shape as the plan keys it: strides too, since they change the speed
// (an A whose column stride aliases in L1 is packed, one that does not is read in place).
struct GemmShape {
  Trans trans_a = Trans::kNo, trans_b = Trans::kNo;
  int m = 0, n = 0, k = 0, lda = 0, ldb = 0, ldc = 0;
  bool operator==(const GemmShape&) const = default;
};
// e.g. "nt_256x128x400" (trans_a, trans_b, m x n x k).
std::string GemmShapeName(const GemmShape& shape);

struct GemmPlanEntry {
  GemmShape shape;
  GemmChoice choice = GemmChoice::kReference;
  // false: decided by the fixed rule (tuning off or out of budget, or loaded as such).
  bool measured = false;
  // Best time of each choice timed, seconds (empty unless measured).
  std::vector<std::pair<GemmChoice, double>> seconds;
};

struct GemmTuning {
  bool enabled = false;
  // Wall time all tuning in this process may take, and each shape at most (one round of
  // every choice always runs, however long).
  double budget_seconds = 0.3;
  double shape_seconds = 0.008;
};
// Process-wide; takes effect for shapes not yet in the plan.
void SetGemmTuning(const GemmTuning& tuning);
GemmTuning GetGemmTuning();
// The plan: every fp32 shape kAuto has run (or loaded), in first-seen order.
std::vector<GemmPlanEntry> GemmPlan();
// Adds entries for shapes not yet in the plan, refusing (and not counting) those whose
// choice this CPU cannot run or whose shape is not positive; returns how many it took.
int LoadGemmPlan(const std::vector<GemmPlanEntry>& entries);
void ClearGemmPlan();
// Seconds tuning has taken in this process.
double GemmTuningSeconds();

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
// The kernel named "auto", "packed", "packed_avx2", "packed_avx512" or "reference"
// (learner.gemm, `bench update --gemm`); nullopt for any other name.
std::optional<GemmKernel> ParseGemmKernel(std::string_view name);
// Whether this CPU can run the kernel (kPackedAvx2/kPackedAvx512 need their ISA).
bool GemmKernelAvailable(GemmKernel kernel);
// The fp32 kernel(s) Gemm() uses now, e.g. "packed_avx2_16x6", "eigen", or for kAuto
// "measured_per_shape" with tuning on, else the fixed rule, e.g.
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
