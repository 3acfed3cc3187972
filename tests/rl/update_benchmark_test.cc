#include "libs/rl/update_benchmark.h"

#include <gtest/gtest.h>

#include <map>
#include <sstream>

#include "libs/nn/cpu_features.h"
#include "libs/nn/gemm.h"

namespace softarm::rl {
namespace {

std::map<std::string, std::string> ParseLines(const std::string& text) {
  std::map<std::string, std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) out[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return out;
}

// A short run of the default preset: long enough to print every key, not to measure.
UpdateBenchmarkOptions ShortRun(int batch) {
  UpdateBenchmarkOptions options;
  options.preset = "default";
  options.seconds = 0.02;
  options.roofline_seconds = 0.01;
  options.batch = batch;
  options.peak_seconds = 0.0;
  return options;
}

TEST(UpdateBenchmarkTest, PrintsTheKeysScriptsRead) {
  UpdateBenchmarkOptions options = ShortRun(64);
  options.seconds = 0.05;
  options.roofline_seconds = 0.02;
  options.peak_seconds = 0.02;
  std::ostringstream out;
  ASSERT_EQ(RunUpdateBenchmark(options, out), 0);
  const auto kv = ParseLines(out.str());
  for (const char* key :
       {"updates_per_s", "updates_per_cpu_s", "gflops", "flops_per_update", "blas", "openblas_core",
        "sgemm_gflops", "roofline_fraction", "gemm_kernel", "precision", "peak_gflops",
        "peak_fraction", "sgemm_peak_fraction", "cpu_features", "obs_dim", "actor_anchor"}) {
    EXPECT_TRUE(kv.count(key)) << key << " missing from:\n" << out.str();
  }
  EXPECT_GT(std::stod(kv.at("updates_per_s")), 0.0);
  EXPECT_GT(std::stoull(kv.at("flops_per_update")), 0u);
  EXPECT_EQ(kv.at("skipped_updates"), "0");
  EXPECT_EQ(kv.at("precision"), "fp32");
  EXPECT_GT(std::stod(kv.at("peak_gflops")), 0.0);
  // The fraction is the update's GFLOPS over the peak measured in the same run.
  EXPECT_NEAR(std::stod(kv.at("peak_fraction")),
              std::stod(kv.at("gflops")) / std::stod(kv.at("peak_gflops")), 1e-3);
}

TEST(UpdateBenchmarkTest, ReferenceKernelIsSelectable) {
  UpdateBenchmarkOptions options = ShortRun(32);
  options.gemm = "reference";
  std::ostringstream out;
  ASSERT_EQ(RunUpdateBenchmark(options, out), 0);
  const auto kv = ParseLines(out.str());
  EXPECT_EQ(kv.at("gemm_kernel"), kv.at("blas"));
  EXPECT_EQ(kv.count("peak_gflops"), 0u);
  options.gemm = "fastest";
  std::ostringstream bad;
  EXPECT_EQ(RunUpdateBenchmark(options, bad), 2);
}

TEST(UpdateBenchmarkTest, Bf16NeedsAvx512Bf16) {
  if (nn::CpuFeatures().avx512bf16) GTEST_SKIP() << "this CPU has AVX512_BF16";
  UpdateBenchmarkOptions options;
  options.precision = "bf16";
  std::ostringstream out;
  EXPECT_EQ(RunUpdateBenchmark(options, out), 2);
  EXPECT_NE(out.str().find("AVX512_BF16"), std::string::npos) << out.str();
  EXPECT_EQ(nn::GetGemmKernel(), nn::GemmKernel::kAuto);
}

// `softarm bench update --preset default` passes the trainer preset's learner: the
// benchmark must time that one (observation size, anchored actor), not rl::Preset()'s.
TEST(UpdateBenchmarkTest, TimesTheLearnerItIsGivenRatherThanThePresetsBareSettings) {
  UpdateBenchmarkOptions options = ShortRun(32);
  std::ostringstream bare;
  ASSERT_EQ(RunUpdateBenchmark(options, bare), 0);
  const auto bare_kv = ParseLines(bare.str());
  EXPECT_EQ(bare_kv.at("actor_anchor"), "0");

  LearnerSettings learner = *Preset("default");
  learner.obs_dim = 21;
  learner.actor_anchor = true;
  learner.actor_anchor_keep.assign(21, 0.0f);
  options.learner = learner;
  std::ostringstream out;
  ASSERT_EQ(RunUpdateBenchmark(options, out), 0);
  const auto kv = ParseLines(out.str());
  EXPECT_EQ(kv.at("obs_dim"), "21");
  EXPECT_EQ(kv.at("actor_anchor"), "1");
  EXPECT_EQ(kv.at("batch"), "32");
  // The anchored actor runs 2 x batch columns: more work per update than the bare preset.
  EXPECT_GT(std::stoull(kv.at("flops_per_update")), std::stoull(bare_kv.at("flops_per_update")));
}

// auto measures its kernels in the warm-up and says what it chose for every shape;
// "all" times auto against each kernel the CPU can run in the same run. Afterwards the
// process is back to untuned kAuto.
TEST(UpdateBenchmarkTest, AllTimesAutoAgainstEveryKernelAndPrintsThePlan) {
  UpdateBenchmarkOptions options = ShortRun(32);
  options.gemm = "all";
  options.seconds = 0.1;
  std::ostringstream out;
  ASSERT_EQ(RunUpdateBenchmark(options, out), 0);
  const auto kv = ParseLines(out.str());
  EXPECT_EQ(kv.at("gemm_kernel"), "measured_per_shape");
  const int shapes = std::stoi(kv.at("gemm_plan_shapes"));
  EXPECT_GT(shapes, 3);
  EXPECT_EQ(std::stoi(kv.at("gemm_plan_measured")), shapes);
  int plan_lines = 0;
  for (const auto& [key, value] : kv) {
    if (key.rfind("gemm_plan_", 0) != 0 || key == "gemm_plan_shapes" ||
        key == "gemm_plan_measured") {
      continue;
    }
    ++plan_lines;
    EXPECT_TRUE(nn::ParseGemmChoice(value).has_value()) << key << "=" << value;
  }
  EXPECT_EQ(plan_lines, shapes);
  for (const char* kernel : {"auto", "reference"}) {
    EXPECT_GT(std::stod(kv.at(std::string("updates_per_s_") + kernel)), 0.0) << kernel;
  }
  EXPECT_EQ(kv.count("updates_per_s_packed_avx512"),
            nn::GemmKernelAvailable(nn::GemmKernel::kPackedAvx512) ? 1u : 0u);
  EXPECT_GT(std::stod(kv.at("auto_over_best_single")), 0.0);
  EXPECT_FALSE(nn::GetGemmTuning().enabled);
  EXPECT_TRUE(nn::GemmPlan().empty());
  EXPECT_EQ(nn::GetGemmKernel(), nn::GemmKernel::kAuto);
}

TEST(UpdateBenchmarkTest, RefusesUnknownPreset) {
  UpdateBenchmarkOptions options;
  options.preset = "nope";
  std::ostringstream out;
  EXPECT_EQ(RunUpdateBenchmark(options, out), 2);
  EXPECT_NE(out.str().find("unknown preset"), std::string::npos);
}

}  // namespace
}  // namespace softarm::rl
