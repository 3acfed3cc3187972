// A short run of the two-process benchmark on both backends (figures are not checked:
// 2 shared cores make them meaningless here; docs/benchmarks.md has them).
#include "libs/transport/benchmark.h"

#include <gtest/gtest.h>

#include <sstream>

namespace softarm::transport {
namespace {

class BenchmarkTest : public ::testing::TestWithParam<Backend> {};

TEST_P(BenchmarkTest, ShortRunReportsEveryKey) {
  TransportBenchmarkOptions o;
  o.backend = GetParam();
  o.seconds = 0.5;
  o.weights_samples = 5;
  o.domain_id = GetParam() == Backend::kFastDds ? 101 : 102;
  std::ostringstream out;
  EXPECT_EQ(RunTransportBenchmark(o, out), 0) << out.str();
  for (const char* key : {"backend=", "transitions_per_s=", "weights_p50_ms=", "weights_p99_ms="}) {
    EXPECT_NE(out.str().find(key), std::string::npos) << key << " missing in\n" << out.str();
  }
  EXPECT_NE(out.str().find("weights_received=5"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("rejected=0"), std::string::npos) << out.str();
}

INSTANTIATE_TEST_SUITE_P(Backends, BenchmarkTest,
                         ::testing::Values(Backend::kFastDds, Backend::kCycloneDds),
                         [](const auto& info) { return std::string(BackendName(info.param)); });

}  // namespace
}  // namespace softarm::transport
