// Validators and sequence tracking without any DDS.
#include "libs/transport/validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "libs/transport/sample_messages.h"

namespace softarm::transport {
namespace {

const ValidationLimits kLimits;

RejectReason ReasonOf(const Verdict& v) {
  EXPECT_FALSE(v.ok);
  return v.reason;
}

TEST(ValidationTest, SampleMessagesAreValid) {
  EXPECT_TRUE(ValidateTransitionBatch(SampleTransitionBatch("w", 1, 64), kLimits).ok);
  EXPECT_TRUE(ValidateActorWeights(SampleActorWeights(1, 100000), kLimits).ok);
  EXPECT_TRUE(ValidateMetrics(SampleMetrics("x", 1), kLimits).ok);
  EXPECT_TRUE(ValidateEvaluationReport(SampleEvaluationReport(1), kLimits).ok);
}

TEST(ValidationTest, TransitionBatchReasons) {
  const auto good = SampleTransitionBatch("w", 1, 8);
  auto b = good;
  b.set_schema_version(0);
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, kLimits)), RejectReason::kBadSchemaVersion);
  b = good;
  b.set_count(9);
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, kLimits)), RejectReason::kBadShape);
  b = good;
  b.mutable_goal()->RemoveLast();
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, kLimits)), RejectReason::kBadShape);
  b = good;
  b.mutable_terminal()->pop_back();
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, kLimits)), RejectReason::kBadShape);
  b = good;
  b.set_obs_dim(kLimits.max_obs_dim + 1);
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, kLimits)), RejectReason::kBadShape);
  b = good;
  b.clear_worker_id();
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, kLimits)), RejectReason::kBadShape);
  b = good;
  b.set_next_obs(3, std::numeric_limits<float>::infinity());
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, kLimits)), RejectReason::kNonFinite);
  b = good;
  b.set_goal(0, std::nanf(""));
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, kLimits)), RejectReason::kNonFinite);
  b = good;
  b.set_action(2, -1.01f);
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, kLimits)), RejectReason::kOutOfBounds);
  ValidationLimits tight;
  tight.reward_min = -0.5f;
  b = good;
  b.set_reward(0, -0.75f);
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, tight)), RejectReason::kOutOfBounds);
  b = good;
  (*b.mutable_truncated())[0] = 2;
  EXPECT_EQ(ReasonOf(ValidateTransitionBatch(b, kLimits)), RejectReason::kOutOfBounds);
}

TEST(ValidationTest, NetworkShapes) {
  const auto good = SampleActorWeights(1, 10000);
  auto w = good;
  w.mutable_actor()->mutable_layers(0)->mutable_weights()->RemoveLast();
  EXPECT_EQ(ReasonOf(ValidateActorWeights(w, kLimits)), RejectReason::kBadShape);
  w = good;
  w.mutable_actor()->mutable_layers(2)->mutable_biases()->Add(0.0f);
  EXPECT_EQ(ReasonOf(ValidateActorWeights(w, kLimits)), RejectReason::kBadShape);
  w = good;
  w.mutable_actor()->set_input_size(5);
  EXPECT_EQ(ReasonOf(ValidateActorWeights(w, kLimits)), RejectReason::kBadShape);
  w = good;
  w.mutable_actor()->add_output_scale(1.0f);
  EXPECT_EQ(ReasonOf(ValidateActorWeights(w, kLimits)), RejectReason::kBadShape);
  w = good;
  w.mutable_actor()->set_format_version(2);
  EXPECT_EQ(ReasonOf(ValidateActorWeights(w, kLimits)), RejectReason::kBadSchemaVersion);
  w = good;
  w.mutable_actor()->mutable_layers(1)->set_weights(0, std::nanf(""));
  EXPECT_EQ(ReasonOf(ValidateActorWeights(w, kLimits)), RejectReason::kNonFinite);
  w = good;
  w.clear_actor();
  EXPECT_EQ(ReasonOf(ValidateActorWeights(w, kLimits)), RejectReason::kBadShape);
}

TEST(ValidationTest, OtherMessages) {
  auto m = SampleMetrics("x", 1);
  m.mutable_gauges(0)->set_value(std::nan(""));
  EXPECT_EQ(ReasonOf(ValidateMetrics(m, kLimits)), RejectReason::kNonFinite);
  auto r = SampleEvaluationReport(1);
  r.set_success_rate(1.5);
  EXPECT_EQ(ReasonOf(ValidateEvaluationReport(r, kLimits)), RejectReason::kOutOfBounds);
  proto::PolicyRequest q;
  q.set_schema_version(kSchemaVersion);
  EXPECT_EQ(ReasonOf(ValidatePolicyRequest(q, kLimits)), RejectReason::kBadShape);
  proto::PolicyReply p;
  p.set_schema_version(kSchemaVersion);
  p.set_request_id(1);
  p.set_client_id("c");
  EXPECT_TRUE(ValidatePolicyReply(p, kLimits).ok);  // not found: no policy needed
  p.set_found(true);
  EXPECT_EQ(ReasonOf(ValidatePolicyReply(p, kLimits)), RejectReason::kBadSchemaVersion);
}

TEST(SequenceTrackerTest, GapsDuplicatesAndSenders) {
  SequenceTracker t;
  EXPECT_EQ(t.Observe("a", 5).outcome, SequenceTracker::Outcome::kInOrder);  // baseline
  EXPECT_EQ(t.Observe("a", 6).outcome, SequenceTracker::Outcome::kInOrder);
  const auto gap = t.Observe("a", 9);
  EXPECT_EQ(gap.outcome, SequenceTracker::Outcome::kGap);
  EXPECT_EQ(gap.missing, 2u);
  EXPECT_EQ(t.Observe("a", 9).outcome, SequenceTracker::Outcome::kDuplicate);
  EXPECT_EQ(t.Observe("a", 7).outcome, SequenceTracker::Outcome::kDuplicate);
  EXPECT_EQ(t.Observe("b", 1).outcome, SequenceTracker::Outcome::kInOrder);
}

TEST(RejectCountersTest, PerSenderSnapshot) {
  RejectCounters c(Topic::kMetrics);
  c.Accept("a");
  c.Reject("b", RejectReason::kNonFinite);
  c.Reject("b", RejectReason::kNonFinite);
  c.Gap("a", 3);
  const RejectStats s = c.Snapshot();
  EXPECT_EQ(s.accepted, 1u);
  EXPECT_EQ(s.rejected_for(RejectReason::kNonFinite), 2u);
  EXPECT_EQ(s.missing, 3u);
  ASSERT_EQ(s.senders.size(), 2u);
  EXPECT_EQ(s.senders[1].sender, "b");
  EXPECT_EQ(s.senders[1].rejected[static_cast<std::size_t>(RejectReason::kNonFinite)], 2u);
  for (std::size_t i = 0; i < kRejectReasonCount; ++i) {
    EXPECT_NE(RejectReasonName(static_cast<RejectReason>(i)), "unknown");
  }
}

TEST(LogRejectTest, FloodDoesNotThrow) {
  for (int i = 0; i < 10000; ++i)
    LogReject(Topic::kTransitions, "x", RejectReason::kBadShape, "flood");
}

}  // namespace
}  // namespace softarm::transport
