// `softarm bench peak`'s output contract (libs/nn/fma_peak.h); not a speed test: the
// figures only have to be positive and the bf16 line must say what this CPU can do.
#include "libs/nn/fma_peak.h"

#include <gtest/gtest.h>

#include <sstream>

#include "libs/nn/cpu_features.h"

namespace softarm::nn {
namespace {

TEST(FmaPeakTest, PrintsFp32PeakAndBf16OnlyWhereTheCpuHasIt) {
  std::ostringstream out;
  ASSERT_EQ(RunPeakBenchmark(0.02, out), 0);
  const std::string text = out.str();
  EXPECT_NE(text.find("bench=peak\n"), std::string::npos) << text;
  EXPECT_NE(text.find("fp32_peak_gflops="), std::string::npos) << text;
  EXPECT_NE(text.find("cpu_features=" + CpuFeatureList() + "\n"), std::string::npos) << text;
  EXPECT_GT(MeasureFp32Peak(0.02).gflops, 0.0);
  if (CpuFeatures().avx512bf16) {
    EXPECT_NE(text.find("bf16_peak_gflops="), std::string::npos) << text;
    ASSERT_TRUE(MeasureBf16Peak(0.02).has_value());
  } else {
    EXPECT_NE(text.find("bf16=unavailable"), std::string::npos) << text;
    EXPECT_FALSE(MeasureBf16Peak(0.02).has_value());
  }
  if (CpuFeatures().avx2 && CpuFeatures().fma && !CpuFeatures().avx512f) {
    EXPECT_NE(text.find("fp32_kernel=avx2_fma_ymm_12chains"), std::string::npos) << text;
  }
}

}  // namespace
}  // namespace softarm::nn
