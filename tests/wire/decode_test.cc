// Decode: the one boundary check of a received payload (parse, then the validator).
#include "libs/wire/decode.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <span>
#include <string>

#include "libs/wire/sample_messages.h"

namespace softarm::wire {
namespace {

std::span<const std::uint8_t> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(DecodeTest, ValidBytesRoundTrip) {
  const auto sent = SampleTransitionBatch("w", 4, 16);
  const std::string bytes = sent.SerializeAsString();
  proto::TransitionBatch got;
  ASSERT_TRUE(Decode(Bytes(bytes), Limits{}, &got).ok);
  EXPECT_EQ(got.SerializeAsString(), bytes);
}

TEST(DecodeTest, GarbageIsUnparsable) {
  const std::string junk = "\xff\xff\xff\xff not protobuf";
  proto::ActorWeights w;
  const Verdict v = Decode(Bytes(junk), Limits{}, &w);
  EXPECT_EQ(v.reason, RejectReason::kUnparsable);
  EXPECT_EQ(v.detail, "protobuf parse failed");
}

TEST(DecodeTest, ParsedMessagesAreValidated) {
  auto m = SampleMetrics("x", 1);
  m.mutable_gauges(0)->set_value(std::nan(""));
  proto::Metrics got;
  EXPECT_EQ(Decode(Bytes(m.SerializeAsString()), Limits{}, &got).reason, RejectReason::kNonFinite);
  auto r = SampleEvaluationReport(3);
  r.set_schema_version(2);
  proto::EvaluationReport got_report;
  EXPECT_EQ(Decode(Bytes(r.SerializeAsString()), Limits{}, &got_report).reason,
            RejectReason::kBadSchemaVersion);
}

TEST(DecodeTest, ConfiguredLimitsApply) {
  const std::string bytes = SampleTransitionBatch("w", 1, 10).SerializeAsString();
  Limits small;
  small.max_batch_count = 9;
  proto::TransitionBatch got;
  EXPECT_TRUE(Decode(Bytes(bytes), Limits{}, &got).ok);
  EXPECT_EQ(Decode(Bytes(bytes), small, &got).reason, RejectReason::kBadShape);
}

}  // namespace
}  // namespace softarm::wire
