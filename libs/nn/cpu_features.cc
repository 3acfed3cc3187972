#include "libs/nn/cpu_features.h"

namespace softarm::nn {

const CpuFeatureSet& CpuFeatures() {
  static const CpuFeatureSet features = [] {
    CpuFeatureSet f;
#if defined(__x86_64__) || defined(__i386__)
    __builtin_cpu_init();
    f.avx2 = __builtin_cpu_supports("avx2") != 0;
    f.fma = __builtin_cpu_supports("fma") != 0;
    f.avx512f = __builtin_cpu_supports("avx512f") != 0;
    // vdpbf16ps is an EVEX instruction: it needs AVX512F (and the kernel uses BW/VL).
    f.avx512bf16 = f.avx512f && __builtin_cpu_supports("avx512bw") != 0 &&
                   __builtin_cpu_supports("avx512vl") != 0 &&
                   __builtin_cpu_supports("avx512bf16") != 0;
#endif
    return f;
  }();
  return features;
}

std::string CpuFeatureList() {
  const CpuFeatureSet& f = CpuFeatures();
  std::string out;
  auto add = [&out](bool has, const char* name) {
    if (!has) return;
    if (!out.empty()) out += ",";
    out += name;
  };
  add(f.avx2, "avx2");
  add(f.fma, "fma");
  add(f.avx512f, "avx512f");
  add(f.avx512bf16, "avx512bf16");
  return out.empty() ? "none" : out;
}

}  // namespace softarm::nn
