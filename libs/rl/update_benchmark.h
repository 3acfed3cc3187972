// `softarm bench update`: learner update throughput (the preset's algorithm) on one
// thread, against this machine's single-thread sgemm roofline measured in the same run.
// Measurement code: it lives in the softarm::rl_bench target, not in softarm::rl.
//
// Contract: RunUpdateBenchmark() pins BLAS to one thread, builds a learner from the
// preset (replay shrunk to a small ring of random transitions: only the update is
// timed), warms up, then runs Step() (sample + update) for `seconds` and prints
// key=value lines to `out`: preset, algorithm, blas, openblas_core, batch, obs_dim,
// actor_anchor,
// flops_per_update (counted from the GEMMs actually issued), updates_per_s (wall clock),
// updates_per_cpu_s (this thread's CPU time, robust to other load on a shared machine),
// gflops (per CPU second), sgemm_<shape>_gflops at the update's big shapes (per CPU
// second), sgemm_gflops (the best of them) and roofline_fraction = gflops / sgemm_gflops;
// then the core's register-only fp32 FMA peak measured in the same run
// (libs/nn/fma_peak.h): peak_gflops, peak_fraction = gflops / peak_gflops and
// sgemm_peak_fraction = sgemm_gflops / peak_gflops; gemm_kernel names the GEMM used
// (options.gemm: auto, packed, packed_avx2, packed_avx512 or reference) and precision the
// learner's (fp32, or bf16 where the CPU allows it). With auto, the warm-up measures the
// kernel of every shape (nn::SetGemmTuning) and gemm_tuning_seconds, gemm_plan_shapes and
// one gemm_plan_<shape>=<kernel> line per shape say what it chose. options.gemm "all"
// times auto against every kernel the CPU can run, in 5 interleaved rounds within
// `seconds`, and adds updates_per_s_<kernel> (medians), best_single_kernel and
// auto_over_best_single; the other figures are then auto's.
// Blocks for about seconds + 5 s. Returns 0, or 2 with a message on `out` for an unknown
// preset, a bad option, a kernel or bf16 the CPU cannot run.
#ifndef SOFTARM_LIBS_RL_UPDATE_BENCHMARK_H_
#define SOFTARM_LIBS_RL_UPDATE_BENCHMARK_H_

#include <optional>
#include <ostream>
#include <string>

#include "libs/rl/learner_settings.h"

namespace softarm::rl {

struct UpdateBenchmarkOptions {
  // Learner preset: "paper" or "default".
  std::string preset = "paper";
  // The learner to time, when set: e.g. a trainer preset's (agent::TrainerPreset), which
  // adds what rl::Preset() does not know, the observation size of the preset's layout,
  // the zero-anchored actor and gamma, so the figure is the update `softarm train` runs.
  // Unset: rl::Preset(preset). batch and precision below still apply.
  std::optional<LearnerSettings> learner;
  // Seconds of timed updates (after warm-up).
  double seconds = 10.0;
  // Minibatch size; 0 keeps the preset's.
  int batch = 256;
  // Seconds spent timing each sgemm shape of the roofline.
  double roofline_seconds = 0.7;
  std::uint64_t seed = 1;
  // GEMM kernel (nn::SetGemmKernel): "auto", "packed", "packed_avx2", "packed_avx512",
  // "reference", or "all" (auto against each).
  std::string gemm = "auto";
  // learner.precision: "fp32", "bf16" (refused, exit 2, without AVX512_BF16), or "auto"
  // (bf16 where the CPU has it, else fp32; printed as what it resolved to).
  std::string precision = "fp32";
  // Seconds of the register-only peak measurement; 0 skips it.
  double peak_seconds = 1.0;
  // learner.threads: GEMM threads of the update. Above 1 the CPU seconds (and the GFLOPS
  // per CPU second) are the whole process's, so they include the helpers' spinning.
  int threads = 1;
};

int RunUpdateBenchmark(const UpdateBenchmarkOptions& options, std::ostream& out);

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_UPDATE_BENCHMARK_H_
