// What the running CPU can execute, detected once at run time (CPUID through GCC's
// __builtin_cpu_supports), so that one binary built for any -march baseline takes the
// fastest kernel the host has and never executes an instruction it lacks.
//
// Contract: CpuFeatures() is computed on first use and cached; thread-safe; never fails
// (a CPU that cannot be queried reports no optional feature). CpuFeatureList() renders
// the detected flags as "avx2,fma,..." for benchmark output. CpuModel() names the CPU
// (CPUID brand string, family, model, stepping) for caches keyed by the CPU.
#ifndef SOFTARM_LIBS_NN_CPU_FEATURES_H_
#define SOFTARM_LIBS_NN_CPU_FEATURES_H_

#include <string>

namespace softarm::nn {

struct CpuFeatureSet {
  // 8-wide fp32 vectors and fused multiply-add: the packed GEMM's AVX2 micro-kernel.
  bool avx2 = false;
  bool fma = false;
  // 16-wide vectors with masks: the packed GEMM's AVX-512 micro-kernel (needs all three).
  bool avx512f = false;
  bool avx512dq = false;
  bool avx512vl = false;
  // vdpbf16ps: bf16 pair dot products with fp32 accumulation (learner.precision bf16).
  bool avx512bf16 = false;
};

const CpuFeatureSet& CpuFeatures();
std::string CpuFeatureList();
std::string CpuModel();

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_CPU_FEATURES_H_
