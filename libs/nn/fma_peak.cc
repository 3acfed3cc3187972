#include "libs/nn/fma_peak.h"

#include <time.h>

#include <cstdint>

#include "libs/nn/cpu_features.h"

namespace softarm::nn {
namespace {

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The loops are inline assembly so that the compiler can neither spill an accumulator
// nor fold the chain: 12 vfmadd231ps per iteration on ymm0..11 (or zmm0..11) from two
// source registers, nothing else but the loop counter.
// One "op %reg12, %reg13, %regN" line.
#define SOFTARM_PEAK_OP(op, reg, n) op " %%" reg "12, %%" reg "13, %%" reg #n "\n\t"
#define SOFTARM_FMA12(op, reg) \
  SOFTARM_PEAK_OP(op, reg, 0)  \
  SOFTARM_PEAK_OP(op, reg, 1)  \
  SOFTARM_PEAK_OP(op, reg, 2)  \
  SOFTARM_PEAK_OP(op, reg, 3)  \
  SOFTARM_PEAK_OP(op, reg, 4)  \
  SOFTARM_PEAK_OP(op, reg, 5)  \
  SOFTARM_PEAK_OP(op, reg, 6)  \
  SOFTARM_PEAK_OP(op, reg, 7)  \
  SOFTARM_PEAK_OP(op, reg, 8)  \
  SOFTARM_PEAK_OP(op, reg, 9)  \
  SOFTARM_PEAK_OP(op, reg, 10) \
  SOFTARM_PEAK_OP(op, reg, 11)

#if defined(__x86_64__)
#define SOFTARM_CLOBBER_12                                                                 \
  "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5", "xmm6", "xmm7", "xmm8", "xmm9", "xmm10", \
      "xmm11", "xmm12", "xmm13"

// The accumulators start at zero and the sources are zero: no denormals, no overflow.
__attribute__((target("avx2,fma"))) void Avx2Loop(std::int64_t iterations) {
  __asm__ volatile(
      "vxorps %%ymm0, %%ymm0, %%ymm0\n\t"
      "vmovaps %%ymm0, %%ymm1\n\tvmovaps %%ymm0, %%ymm2\n\tvmovaps %%ymm0, %%ymm3\n\t"
      "vmovaps %%ymm0, %%ymm4\n\tvmovaps %%ymm0, %%ymm5\n\tvmovaps %%ymm0, %%ymm6\n\t"
      "vmovaps %%ymm0, %%ymm7\n\tvmovaps %%ymm0, %%ymm8\n\tvmovaps %%ymm0, %%ymm9\n\t"
      "vmovaps %%ymm0, %%ymm10\n\tvmovaps %%ymm0, %%ymm11\n\tvmovaps %%ymm0, %%ymm12\n\t"
      "vmovaps %%ymm0, %%ymm13\n\t"
      "1:\n\t" SOFTARM_FMA12("vfmadd231ps", "ymm") "dec %0\n\tjnz 1b\n\tvzeroupper\n\t"
      : "+r"(iterations)
      :
      : "cc", SOFTARM_CLOBBER_12);
}

// Written for AVX-512 CPUs; only run where CpuFeatures().avx512f (not executed on the
// AVX2-only machine this was developed on).
__attribute__((target("avx512f"))) void Avx512Loop(std::int64_t iterations) {
  __asm__ volatile(
      "vpxord %%zmm0, %%zmm0, %%zmm0\n\t"
      "vmovaps %%zmm0, %%zmm1\n\tvmovaps %%zmm0, %%zmm2\n\tvmovaps %%zmm0, %%zmm3\n\t"
      "vmovaps %%zmm0, %%zmm4\n\tvmovaps %%zmm0, %%zmm5\n\tvmovaps %%zmm0, %%zmm6\n\t"
      "vmovaps %%zmm0, %%zmm7\n\tvmovaps %%zmm0, %%zmm8\n\tvmovaps %%zmm0, %%zmm9\n\t"
      "vmovaps %%zmm0, %%zmm10\n\tvmovaps %%zmm0, %%zmm11\n\tvmovaps %%zmm0, %%zmm12\n\t"
      "vmovaps %%zmm0, %%zmm13\n\t"
      "1:\n\t" SOFTARM_FMA12("vfmadd231ps", "zmm") "dec %0\n\tjnz 1b\n\tvzeroupper\n\t"
      : "+r"(iterations)
      :
      : "cc", SOFTARM_CLOBBER_12);
}

// vdpbf16ps zmm: only where CpuFeatures().avx512bf16.
__attribute__((target("avx512f,avx512bf16"))) void Bf16Loop(std::int64_t iterations) {
  __asm__ volatile(
      "vpxord %%zmm0, %%zmm0, %%zmm0\n\t"
      "vmovaps %%zmm0, %%zmm1\n\tvmovaps %%zmm0, %%zmm2\n\tvmovaps %%zmm0, %%zmm3\n\t"
      "vmovaps %%zmm0, %%zmm4\n\tvmovaps %%zmm0, %%zmm5\n\tvmovaps %%zmm0, %%zmm6\n\t"
      "vmovaps %%zmm0, %%zmm7\n\tvmovaps %%zmm0, %%zmm8\n\tvmovaps %%zmm0, %%zmm9\n\t"
      "vmovaps %%zmm0, %%zmm10\n\tvmovaps %%zmm0, %%zmm11\n\tvmovaps %%zmm0, %%zmm12\n\t"
      "vmovaps %%zmm0, %%zmm13\n\t"
      "1:\n\t" SOFTARM_FMA12("vdpbf16ps", "zmm") "dec %0\n\tjnz 1b\n\tvzeroupper\n\t"
      : "+r"(iterations)
      :
      : "cc", SOFTARM_CLOBBER_12);
}
#endif

// Portable fallback: 12 scalar chains; a lower bound, not the peak.
void ScalarLoop(std::int64_t iterations) {
  volatile float sink = 0.0f;
  float acc[12] = {};
  const float a = sink, b = sink;
  for (std::int64_t i = 0; i < iterations; ++i) {
    for (float& x : acc) x = x * a + b;
  }
  float sum = 0.0f;
  for (float x : acc) sum += x;
  sink = sum;
}

// Runs loop in growing batches until `seconds` of CPU time; returns GFLOPS per CPU second.
template <typename Loop>
double Time(Loop loop, double flops_per_iteration, double seconds) {
  loop(std::int64_t{1} << 16);  // warm up the vector unit (license / power state)
  std::int64_t iterations = std::int64_t{1} << 20, total = 0;
  const double start = ThreadCpuSeconds();
  double elapsed = 0.0;
  do {
    loop(iterations);
    total += iterations;
    elapsed = ThreadCpuSeconds() - start;
    if (elapsed < seconds / 8) iterations *= 2;
  } while (elapsed < seconds);
  return flops_per_iteration * static_cast<double>(total) / elapsed * 1e-9;
}

}  // namespace

PeakResult MeasureFp32Peak(double seconds) {
#if defined(__x86_64__)
  const CpuFeatureSet& f = CpuFeatures();
  if (f.avx512f) return {"avx512f_fma_zmm_12chains", Time(Avx512Loop, 12.0 * 32.0, seconds)};
  if (f.avx2 && f.fma) return {"avx2_fma_ymm_12chains", Time(Avx2Loop, 12.0 * 16.0, seconds)};
#endif
  return {"scalar_12chains (not a peak)", Time(ScalarLoop, 12.0 * 2.0, seconds)};
}

std::optional<PeakResult> MeasureBf16Peak(double seconds) {
#if defined(__x86_64__)
  if (CpuFeatures().avx512bf16) {
    return PeakResult{"avx512bf16_vdpbf16ps_zmm_12chains", Time(Bf16Loop, 12.0 * 64.0, seconds)};
  }
#endif
  (void)seconds;
  return std::nullopt;
}

int RunPeakBenchmark(double seconds, std::ostream& out) {
  const PeakResult fp32 = MeasureFp32Peak(seconds);
  out << "bench=peak\n"
      << "cpu_features=" << CpuFeatureList() << "\n"
      << "threads=1\n"
      << "fp32_kernel=" << fp32.kernel << "\n"
      << "fp32_peak_gflops=" << fp32.gflops << "\n";
  if (const std::optional<PeakResult> bf16 = MeasureBf16Peak(seconds)) {
    out << "bf16_kernel=" << bf16->kernel << "\n"
        << "bf16_peak_gflops=" << bf16->gflops << "\n"
        << "bf16_over_fp32=" << bf16->gflops / fp32.gflops << "\n";
  } else {
    out << "bf16=unavailable (this CPU has no AVX512_BF16)\n";
  }
  return 0;
}

}  // namespace softarm::nn
