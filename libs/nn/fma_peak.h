// `softarm bench peak`: the core's arithmetic peak, measured by register-only kernels
// (no loads or stores in the timed loop), against which the learner's GEMM throughput
// is reported (libs/rl/update_benchmark.h). Measurement code: it lives in the
// softarm::nn_bench target, not in softarm::nn.
//
// Contract: MeasureFp32Peak() times fused multiply-adds on 12 independent accumulator
// registers (enough for 2 FMA pipes x 4-6 cycles of latency on current x86 cores) for
// about `seconds` of this thread's CPU time, using the widest vectors the CPU has
// (AVX-512 zmm where present, else AVX2+FMA ymm; a portable scalar loop elsewhere, which
// is not a peak) and returns GFLOPS per CPU second (an FMA counts 2 flops per lane).
// MeasureBf16Peak() does the same with vdpbf16ps (each instruction: 16 lanes x 2 bf16
// products summed into fp32 = 64 flops) and returns nullopt where the CPU lacks
// AVX512_BF16: nothing is executed that the CPU cannot run (nn::CpuFeatures()).
// RunPeakBenchmark() prints key=value lines (bench, cpu_features, fp32_kernel,
// fp32_peak_gflops, bf16_kernel, bf16_peak_gflops or bf16=unavailable ...) and returns 0.
#ifndef SOFTARM_LIBS_NN_FMA_PEAK_H_
#define SOFTARM_LIBS_NN_FMA_PEAK_H_

#include <optional>
#include <ostream>
#include <string>

namespace softarm::nn {

struct PeakResult {
  // e.g. "avx2_fma_ymm_12chains".
  std::string kernel;
  double gflops = 0.0;
};

PeakResult MeasureFp32Peak(double seconds);
std::optional<PeakResult> MeasureBf16Peak(double seconds);

int RunPeakBenchmark(double seconds, std::ostream& out);

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_FMA_PEAK_H_
