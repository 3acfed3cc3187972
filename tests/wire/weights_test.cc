// ValidateNetwork / ValidateActorWeights: every way a network or a weights broadcast is
// refused, with its reason and wording.
#include "libs/wire/weights.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "libs/wire/sample_messages.h"

namespace softarm::wire {
namespace {

const Limits kLimits;

void ExpectRejected(const proto::ActorWeights& w, RejectReason reason, const std::string& fragment,
                    const Limits& limits = kLimits) {
  const Verdict v = ValidateActorWeights(w, limits);
  ASSERT_FALSE(v.ok);
  EXPECT_EQ(v.reason, reason) << v.detail;
  EXPECT_NE(v.detail.find(fragment), std::string::npos) << v.detail;
}

TEST(WeightsTest, SampleWeightsAreAccepted) {
  EXPECT_TRUE(ValidateActorWeights(SampleActorWeights(1, 100000), kLimits).ok);
}

TEST(WeightsTest, WrongVersionsAreRejected) {
  const auto good = SampleActorWeights(1, 10000);
  auto w = good;
  w.set_schema_version(2);
  ExpectRejected(w, RejectReason::kBadSchemaVersion, "schema_version 2, expected 1");
  w = good;
  w.mutable_actor()->set_format_version(3);
  ExpectRejected(w, RejectReason::kBadSchemaVersion,
                 "network format_version 3 is not known (this build reads 1 and 2)");
  w = good;
  w.set_version(0);
  ExpectRejected(w, RejectReason::kBadShape, "weights version 0");
}

TEST(WeightsTest, MissingActorIsRejected) {
  auto w = SampleActorWeights(1, 10000);
  w.clear_actor();
  ExpectRejected(w, RejectReason::kBadShape, "no actor network");
}

TEST(WeightsTest, WrongLayerWidthsAreRejected) {
  const auto good = SampleActorWeights(1, 10000);
  auto w = good;
  w.mutable_actor()->set_input_size(5);
  ExpectRejected(w, RejectReason::kBadShape, "layer 0: inputs 32 != previous width 5");
  w = good;
  w.mutable_actor()->mutable_layers(0)->mutable_weights()->RemoveLast();
  ExpectRejected(w, RejectReason::kBadShape, "layer 0: ");
  ExpectRejected(w, RejectReason::kBadShape, "weights, expected");
  w = good;
  w.mutable_actor()->mutable_layers(2)->mutable_biases()->Add(0.0f);
  ExpectRejected(w, RejectReason::kBadShape, "layer 2: 4 biases, expected 3");
  w = good;
  w.mutable_actor()->add_output_scale(1.0f);
  ExpectRejected(w, RejectReason::kBadShape, "output scale/bias have 1/0 values, expected 3");
  w = good;
  w.mutable_actor()->mutable_layers(1)->set_activation(proto::ACTIVATION_UNSPECIFIED);
  ExpectRejected(w, RejectReason::kBadShape, "layer 1: unknown activation 0");
}

TEST(WeightsTest, OversizedNetworksAreRejected) {
  const auto good = SampleActorWeights(1, 10000);
  Limits small;
  small.max_layers = 2;
  ExpectRejected(good, RejectReason::kBadShape, "network has 3 layers (1..2)", small);
  small = Limits{};
  small.max_layer_width = 16;
  ExpectRejected(good, RejectReason::kBadShape, "input_size 32 out of range (1..16)", small);
  small.max_layer_width = 32;
  ExpectRejected(good, RejectReason::kBadShape, "layer 0: outputs", small);
  auto w = good;
  for (int i = 0; i <= static_cast<int>(kLimits.max_acks); ++i) w.add_acks()->set_worker_id("w");
  ExpectRejected(w, RejectReason::kBadShape, "too many acks (4097)");
  w = good;
  w.add_acks()->set_worker_id(std::string(kLimits.max_worker_id_bytes + 1, 'x'));
  ExpectRejected(w, RejectReason::kBadShape, "ack without a valid worker id");
}

TEST(WeightsTest, NonFiniteParametersAreRejected) {
  const auto good = SampleActorWeights(1, 10000);
  auto w = good;
  w.mutable_actor()->mutable_layers(1)->set_weights(0, std::nanf(""));
  ExpectRejected(w, RejectReason::kNonFinite, "layer 1: non-finite weight or bias");
  w = good;
  for (int i = 0; i < 3; ++i) {
    w.mutable_actor()->add_output_scale(1.0f);
    w.mutable_actor()->add_output_bias(0.0f);
  }
  EXPECT_TRUE(ValidateActorWeights(w, kLimits).ok);
  w.mutable_actor()->set_output_bias(1, INFINITY);
  ExpectRejected(w, RejectReason::kNonFinite, "non-finite output scale or bias");
}

}  // namespace
}  // namespace softarm::wire
