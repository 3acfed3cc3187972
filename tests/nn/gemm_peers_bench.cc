// Google Benchmark (not a ctest test) of single-thread sgemm on the learner's shapes:
// the project's per-shape choice (auto, measured) and packed kernels, Eigen (this build's reference
// backend), OpenBLAS, BLIS and oneDNN, in one run, so that the fastest per shape can be chosen
// (docs/benchmarks.md):
//   OMP_NUM_THREADS=1 build/tests/nn/nn_gemm_peers_bench --benchmark_min_time=0.5
// GFLOPS are per second of process CPU time (MeasureProcessCPUTime: a library that
// started threads of its own could not hide their work).
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "libs/nn/gemm.h"
#include "tests/nn/gemm_peers.h"

namespace softarm::nn {
namespace {

void ProjectPacked(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
                   const float* b, int ldb, float beta, float* c, int ldc) {
  SetGemmKernel(GemmKernel::kPacked);
  Gemm(ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}

void ProjectPackedAvx2(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a,
                       int lda, const float* b, int ldb, float beta, float* c, int ldc) {
  SetGemmKernel(GemmKernel::kPackedAvx2);
  Gemm(ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}

// The learner's default: the kernel measured fastest per shape (its first call measures).
void ProjectAuto(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
                 const float* b, int ldb, float beta, float* c, int ldc) {
  SetGemmKernel(GemmKernel::kAuto);
  GemmTuning tuning;
  tuning.enabled = true;
  SetGemmTuning(tuning);
  Gemm(ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
  SetGemmTuning(GemmTuning{});
}

void ProjectReference(Trans ta, Trans tb, int m, int n, int k, float alpha, const float* a, int lda,
                      const float* b, int ldb, float beta, float* c, int ldc) {
  SetGemmKernel(GemmKernel::kReference);
  Gemm(ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
}

struct Shape {
  const char* name;
  Trans ta, tb;
  int m, n, k;
};

// The GEMMs of one update (batch 256): forward W x (nn), input gradient W^T delta (tn),
// weight gradient delta x^T (nt), for the paper's 400-wide and the default 256-wide
// hidden layers, the first layers (critic input 15) and the output layers (6 and 1).
const Shape kShapes[] = {
    {"paper_fwd_nn", Trans::kNo, Trans::kNo, 400, 256, 400},
    {"paper_dx_tn", Trans::kYes, Trans::kNo, 400, 256, 400},
    {"paper_dw_nt", Trans::kNo, Trans::kYes, 400, 400, 256},
    {"paper_in_fwd_nn", Trans::kNo, Trans::kNo, 400, 256, 15},
    {"paper_in_dw_nt", Trans::kNo, Trans::kYes, 400, 15, 256},
    {"paper_out6_fwd_nn", Trans::kNo, Trans::kNo, 6, 256, 400},
    {"paper_out1_fwd_nn", Trans::kNo, Trans::kNo, 1, 256, 400},
    {"paper_out1_dw_nt", Trans::kNo, Trans::kYes, 1, 400, 256},
    {"paper_out6_dx_tn", Trans::kYes, Trans::kNo, 400, 256, 6},
    {"default_fwd_nn", Trans::kNo, Trans::kNo, 256, 256, 256},
    {"default_dx_tn", Trans::kYes, Trans::kNo, 256, 256, 256},
    {"default_dw_nt", Trans::kNo, Trans::kYes, 256, 256, 256},
    {"default_out1_fwd_nn", Trans::kNo, Trans::kNo, 1, 256, 256},
    {"default_out1_dw_nt", Trans::kNo, Trans::kYes, 1, 256, 256},
};

void BM_Gemm(benchmark::State& state, peers::GemmFn fn, Shape s) {
  peers::SetPeerThreads(1);
  SetBlasThreads(1);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> a(static_cast<std::size_t>(s.m) * s.k), b(static_cast<std::size_t>(s.k) * s.n),
      c(static_cast<std::size_t>(s.m) * s.n);
  for (float& x : a) x = u(rng);
  for (float& x : b) x = u(rng);
  const int lda = s.ta == Trans::kNo ? s.m : s.k;
  const int ldb = s.tb == Trans::kNo ? s.k : s.n;
  for (auto _ : state) {
    fn(s.ta, s.tb, s.m, s.n, s.k, 1.0f, a.data(), lda, b.data(), ldb, 0.0f, c.data(), s.m);
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  state.counters["GFLOPS"] =
      benchmark::Counter(2.0 * s.m * s.n * s.k * static_cast<double>(state.iterations()) * 1e-9,
                         benchmark::Counter::kIsRate);
  SetGemmKernel(GemmKernel::kAuto);
}

void Register() {
  struct Peer {
    std::string name;
    peers::GemmFn fn;
  };
  std::vector<Peer> list = {{"auto", ProjectAuto},
                            {"packed", ProjectPacked},
                            {std::string("reference_") + BlasBackendName(), ProjectReference},
                            {"openblas", peers::OpenBlasGemm},
                            {"onednn", peers::OneDnnGemm}};
  if (peers::BlisAvailable()) list.push_back({"blis", peers::BlisGemm});
  // "packed" is the widest family; on an AVX-512 CPU the AVX2 one runs as well.
  if (GemmKernelAvailable(GemmKernel::kPackedAvx512)) {
    list.push_back({"packed_avx2", ProjectPackedAvx2});
  }
  // Shape-major, so each shape's peers run back to back (the fairest comparison on a
  // machine shared with other work).
  for (const Shape& s : kShapes) {
    for (const Peer& p : list) {
      benchmark::RegisterBenchmark((std::string(s.name) + "/" + p.name).c_str(), BM_Gemm, p.fn, s)
          ->MeasureProcessCPUTime()
          ->Unit(benchmark::kMicrosecond);
    }
  }
}

}  // namespace
}  // namespace softarm::nn

int main(int argc, char** argv) {
  softarm::nn::Register();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
