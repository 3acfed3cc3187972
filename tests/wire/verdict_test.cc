// Reject reasons: each has the metric name that dashboards and tests read.
#include "libs/wire/verdict.h"

#include <gtest/gtest.h>

#include <cstddef>

namespace softarm::wire {
namespace {

TEST(VerdictTest, EveryReasonHasAMetricName) {
  for (std::size_t i = 0; i < kRejectReasonCount; ++i) {
    EXPECT_NE(RejectReasonName(static_cast<RejectReason>(i)), "unknown");
  }
  EXPECT_EQ(RejectReasonName(RejectReason::kOversized), "oversized");
  EXPECT_EQ(RejectReasonName(RejectReason::kCallbackError), "callback_error");
}

TEST(VerdictTest, OkCarriesNoDetailAndRejectKeepsIt) {
  EXPECT_TRUE(Verdict::Ok().ok);
  EXPECT_TRUE(Verdict::Ok().detail.empty());
  const Verdict v = Verdict::Reject(RejectReason::kNonFinite, "gauge x is non-finite");
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.reason, RejectReason::kNonFinite);
  EXPECT_EQ(v.detail, "gauge x is non-finite");
}

TEST(VerdictTest, ARejectIsABadInputNamingTheFieldAndOkIsOk) {
  EXPECT_TRUE(Verdict::Ok().ToStatus().ok());
  const util::Status status =
      Verdict::Reject(RejectReason::kOutOfBounds, "action[2] = 3 outside [-1, 1]").ToStatus();
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code(), util::ErrorCode::kBadInput);
  EXPECT_EQ(status.error().message(), "action[2] = 3 outside [-1, 1]");
  EXPECT_EQ(status.error().exit_code(), 2);
}

}  // namespace
}  // namespace softarm::wire
