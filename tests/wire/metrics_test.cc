// ValidateMetrics: refusals with their reason and wording.
#include "libs/wire/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "libs/wire/sample_messages.h"

namespace softarm::wire {
namespace {

void ExpectRejected(const proto::Metrics& m, RejectReason reason, const std::string& fragment) {
  const Verdict v = ValidateMetrics(m, Limits{});
  ASSERT_FALSE(v.ok);
  EXPECT_EQ(v.reason, reason) << v.detail;
  EXPECT_NE(v.detail.find(fragment), std::string::npos) << v.detail;
}

TEST(MetricsTest, SampleMetricsAreAccepted) {
  EXPECT_TRUE(ValidateMetrics(SampleMetrics("x", 1), Limits{}).ok);
}

TEST(MetricsTest, RefusalsNameTheProblem) {
  const auto good = SampleMetrics("x", 1);
  auto m = good;
  m.set_schema_version(0);
  ExpectRejected(m, RejectReason::kBadSchemaVersion, "schema_version 0");
  m = good;
  m.clear_source();
  ExpectRejected(m, RejectReason::kBadShape, "no source");
  m = good;
  m.mutable_counters(0)->clear_name();
  ExpectRejected(m, RejectReason::kBadShape, "unnamed counter");
  m = good;
  m.mutable_gauges(0)->set_value(std::nan(""));
  ExpectRejected(m, RejectReason::kNonFinite, "gauge steps_per_s is non-finite");
}

}  // namespace
}  // namespace softarm::wire
