// Sequence tracking, reject counters and reject logging, without any DDS.
#include "libs/transport/reject_stats.h"

#include <gtest/gtest.h>

namespace softarm::transport {
namespace {

using wire::kRejectReasonCount;
using wire::RejectReason;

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
  EXPECT_EQ(s.rejected_total(), 2u);
  EXPECT_EQ(s.missing, 3u);
  ASSERT_EQ(s.senders.size(), 2u);
  EXPECT_EQ(s.senders[1].sender, "b");
  EXPECT_EQ(s.senders[1].rejected[static_cast<std::size_t>(RejectReason::kNonFinite)], 2u);
}

TEST(RejectCountersTest, MetricsNameEveryReason) {
  RejectCounters c(Topic::kTransitions);
  c.Reject("w", RejectReason::kOversized);
  proto::Metrics m;
  AppendRejectCounters(c.Snapshot(), "learner", &m);
  ASSERT_EQ(m.counters_size(), 3 + static_cast<int>(kRejectReasonCount));
  EXPECT_EQ(m.counters(0).name(), "learner.transitions.accepted");
  EXPECT_EQ(m.counters(3).name(), "learner.transitions.rejected.oversized");
  EXPECT_EQ(m.counters(3).value(), 1u);
  EXPECT_EQ(m.counters(3).unit(), "samples");
}

TEST(LogRejectTest, FloodDoesNotThrow) {
  for (int i = 0; i < 10000; ++i)
    LogReject(Topic::kTransitions, "x", RejectReason::kBadShape, "flood");
}

}  // namespace
}  // namespace softarm::transport
