// ValidateEvaluationReport: refusals with their reason and wording.
#include "libs/wire/reports.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "libs/wire/sample_messages.h"

namespace softarm::wire {
namespace {

void ExpectRejected(const proto::EvaluationReport& r, RejectReason reason,
                    const std::string& fragment) {
  const Verdict v = ValidateEvaluationReport(r, Limits{});
  ASSERT_FALSE(v.ok);
  EXPECT_EQ(v.reason, reason) << v.detail;
  EXPECT_NE(v.detail.find(fragment), std::string::npos) << v.detail;
}

TEST(ReportsTest, SampleReportIsAccepted) {
  EXPECT_TRUE(ValidateEvaluationReport(SampleEvaluationReport(1), Limits{}).ok);
}

TEST(ReportsTest, RefusalsNameTheProblem) {
  const auto good = SampleEvaluationReport(1);
  auto r = good;
  r.set_schema_version(7);
  ExpectRejected(r, RejectReason::kBadSchemaVersion, "schema_version 7, expected 1");
  r = good;
  r.set_success_rate(1.5);
  ExpectRejected(r, RejectReason::kOutOfBounds, "success_rate outside [0, 1]");
  r = good;
  r.set_score(std::nan(""));
  ExpectRejected(r, RejectReason::kNonFinite, "non-finite score");
  r = good;
  r.mutable_tasks(2)->set_max_tracking_error_mm(INFINITY);
  ExpectRejected(r, RejectReason::kNonFinite, "task reach_2 non-finite");
  r = good;
  r.mutable_tasks(0)->set_kind(static_cast<proto::TaskKind>(99));
  ExpectRejected(r, RejectReason::kBadShape, "task reach_0 kind unknown");
}

}  // namespace
}  // namespace softarm::wire
