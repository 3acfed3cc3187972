#include "libs/rl/update_benchmark.h"

#include <gtest/gtest.h>

#include <map>
#include <sstream>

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

TEST(UpdateBenchmarkTest, PrintsTheKeysScriptsRead) {
  UpdateBenchmarkOptions options;
  options.preset = "default";
  options.seconds = 0.05;
  options.roofline_seconds = 0.02;
  options.batch = 64;
  std::ostringstream out;
  ASSERT_EQ(RunUpdateBenchmark(options, out), 0);
  const auto kv = ParseLines(out.str());
  for (const char* key : {"updates_per_s", "updates_per_cpu_s", "gflops", "flops_per_update",
                          "blas", "openblas_core", "sgemm_gflops", "roofline_fraction"}) {
    EXPECT_TRUE(kv.count(key)) << key << " missing from:\n" << out.str();
  }
  EXPECT_GT(std::stod(kv.at("updates_per_s")), 0.0);
  EXPECT_GT(std::stoull(kv.at("flops_per_update")), 0u);
  EXPECT_EQ(kv.at("skipped_updates"), "0");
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
