// ValidatePolicyRequest / ValidatePolicyReply: refusals with their reason and wording.
#include "libs/wire/policy.h"

#include <gtest/gtest.h>

#include <string>

#include "libs/wire/sample_messages.h"

namespace softarm::wire {
namespace {

proto::PolicyReply GoodReply() {
  proto::PolicyReply p;
  p.set_schema_version(kSchemaVersion);
  p.set_request_id(1);
  p.set_client_id("c");
  return p;
}

TEST(PolicyTest, RequestNeedsCorrelationIds) {
  proto::PolicyRequest q;
  q.set_schema_version(kSchemaVersion);
  const Verdict v = ValidatePolicyRequest(q, Limits{});
  EXPECT_EQ(v.reason, RejectReason::kBadShape);
  EXPECT_EQ(v.detail, "request without client_id/request_id");
  q.set_client_id("c");
  q.set_request_id(3);
  EXPECT_TRUE(ValidatePolicyRequest(q, Limits{}).ok);
  q.set_schema_version(0);
  EXPECT_EQ(ValidatePolicyRequest(q, Limits{}).reason, RejectReason::kBadSchemaVersion);
}

TEST(PolicyTest, NotFoundReplyNeedsNoPolicy) {
  EXPECT_TRUE(ValidatePolicyReply(GoodReply(), Limits{}).ok);
}

TEST(PolicyTest, FoundReplyChecksPolicyAndReport) {
  proto::PolicyReply p = GoodReply();
  p.set_found(true);
  Verdict v = ValidatePolicyReply(p, Limits{});
  EXPECT_EQ(v.reason, RejectReason::kBadSchemaVersion);
  EXPECT_EQ(v.detail.rfind("policy: ", 0), 0u) << v.detail;
  *p.mutable_policy() = SampleActorWeights(2, 10000);
  v = ValidatePolicyReply(p, Limits{});
  EXPECT_EQ(v.detail.rfind("report: ", 0), 0u) << v.detail;
  *p.mutable_report() = SampleEvaluationReport(2);
  EXPECT_TRUE(ValidatePolicyReply(p, Limits{}).ok);
}

}  // namespace
}  // namespace softarm::wire
