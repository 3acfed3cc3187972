// Google Benchmark micro-benchmarks of the learner's pieces (not a ctest test):
//   build/tests/rl/rl_update_bench --benchmark_min_time=2
// (GEMM peers on the same shapes: tests/nn/gemm_peers_bench.cc.)
#include <benchmark/benchmark.h>

#include <vector>

#include "libs/nn/gemm.h"
#include "libs/rl/learner.h"
#include "tests/rl/learner_test_util.h"

namespace softarm::rl {
namespace {

void BM_Update(benchmark::State& state, const char* preset, nn::GemmKernel kernel) {
  nn::SetBlasThreads(1);
  nn::SetGemmKernel(kernel);
  LearnerSettings s = *Preset(preset);
  s.fit_replay_to_memory = false;
  s.replay.capacity = 4096;
  Learner learner(s);
  testing::FillReplay(&learner, 4096, 1);
  Batch batch = learner.MakeBatch();
  const std::uint64_t flops_before = nn::GemmFlopsThisThread();
  std::int64_t updates = 0;
  for (auto _ : state) {
    learner.Step(&batch);
    ++updates;
  }
  state.counters["GFLOPS"] =
      benchmark::Counter(static_cast<double>(nn::GemmFlopsThisThread() - flops_before) * 1e-9,
                         benchmark::Counter::kIsRate);
  state.counters["updates_per_s"] =
      benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
  nn::SetGemmKernel(nn::GemmKernel::kAuto);
}
// The packed kernel and the build's reference backend, interleaved per preset.
BENCHMARK_CAPTURE(BM_Update, paper_packed, "paper", nn::GemmKernel::kPacked)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Update, paper_reference, "paper", nn::GemmKernel::kReference)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Update, default_packed, "default", nn::GemmKernel::kPacked)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Update, default_reference, "default", nn::GemmKernel::kReference)
    ->Unit(benchmark::kMillisecond);

void BM_Sgemm(benchmark::State& state) {
  nn::SetBlasThreads(1);
  const auto ta = state.range(0) ? nn::Trans::kYes : nn::Trans::kNo;
  const auto tb = state.range(1) ? nn::Trans::kYes : nn::Trans::kNo;
  const int m = 400, n = tb == nn::Trans::kYes ? 400 : 256, k = tb == nn::Trans::kYes ? 256 : 400;
  std::vector<float> a(static_cast<std::size_t>(m) * k, 0.5f),
      b(static_cast<std::size_t>(k) * n, 0.5f), c(static_cast<std::size_t>(m) * n);
  for (auto _ : state) {
    nn::Gemm(ta, tb, m, n, k, 1.0f, a.data(), ta == nn::Trans::kNo ? m : k, b.data(),
             tb == nn::Trans::kNo ? k : n, 0.0f, c.data(), m);
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOPS"] =
      benchmark::Counter(2.0 * m * n * k * static_cast<double>(state.iterations()) * 1e-9,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Sgemm)->Args({0, 0})->Args({1, 0})->Args({0, 1});

}  // namespace
}  // namespace softarm::rl

BENCHMARK_MAIN();
