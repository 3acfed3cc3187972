#include "libs/nn/cpu_features.h"

#include <cstdint>
#include <cstdio>
#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

namespace softarm::nn {

const CpuFeatureSet& CpuFeatures() {
  static const CpuFeatureSet features = [] {
    CpuFeatureSet f;
#if defined(__x86_64__) || defined(__i386__)
    __builtin_cpu_init();
    f.avx2 = __builtin_cpu_supports("avx2") != 0;
    f.fma = __builtin_cpu_supports("fma") != 0;
    f.avx512f = __builtin_cpu_supports("avx512f") != 0;
    f.avx512dq = __builtin_cpu_supports("avx512dq") != 0;
    f.avx512vl = __builtin_cpu_supports("avx512vl") != 0;
    // vdpbf16ps is an EVEX instruction: it needs AVX512F (and the kernel uses BW/VL).
    f.avx512bf16 = f.avx512f && f.avx512dq && __builtin_cpu_supports("avx512bw") != 0 &&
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
  add(f.avx512dq, "avx512dq");
  add(f.avx512vl, "avx512vl");
  add(f.avx512bf16, "avx512bf16");
  return out.empty() ? "none" : out;
}

std::string CpuModel() {
#if defined(__x86_64__) || defined(__i386__)
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  char brand[49] = {};
  if (__get_cpuid(0x80000000u, &eax, &ebx, &ecx, &edx) != 0 && eax >= 0x80000004u) {
    for (unsigned leaf = 0; leaf < 3; ++leaf) {
      __get_cpuid(0x80000002u + leaf, &eax, &ebx, &ecx, &edx);
      const unsigned regs[4] = {eax, ebx, ecx, edx};
      std::memcpy(brand + 16 * leaf, regs, sizeof regs);
    }
  }
  std::string name(brand);
  while (!name.empty() && name.back() == ' ') name.pop_back();
  if (__get_cpuid(1u, &eax, &ebx, &ecx, &edx) != 0) {
    const unsigned base_family = (eax >> 8) & 0xfu;
    const unsigned family = base_family == 0xfu ? base_family + ((eax >> 20) & 0xffu) : base_family;
    const unsigned model =
        ((eax >> 4) & 0xfu) |
        (base_family == 0x6u || base_family == 0xfu ? ((eax >> 16) & 0xfu) << 4 : 0u);
    char buf[64];
    std::snprintf(buf, sizeof buf, " (family %u model %u stepping %u)", family, model, eax & 0xfu);
    name += buf;
  }
  return name.empty() ? "unknown" : name;
#else
  return "unknown";
#endif
}

}  // namespace softarm::nn
