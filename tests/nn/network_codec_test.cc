// nn::Mlp <-> proto::Network: bit-exact round trips, and MlpFromProto refusing what
// wire::ValidateNetwork refuses (files and checkpoints come through it).
#include "libs/nn/network_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "libs/wire/limits.h"

namespace softarm::nn {

namespace {

Mlp MakeActor() {
  std::mt19937_64 rng(3);
  Mlp mlp({.input_size = 9,
           .hidden = {16, 12},
           .output_size = 6,
           .output_activation = Activation::kTanh,
           .output_scale = std::vector<float>(6, 1.0f),
           .output_bias = std::vector<float>(6, 0.0f)});
  mlp.Initialize(rng, 3e-3f);
  for (float& x : mlp.mutable_params()) x += 1e-7f;  // make the bit patterns irregular
  return mlp;
}

TEST(NetworkCodecTest, RoundTripIsBitExact) {
  const Mlp mlp = MakeActor();
  proto::Network net = MlpToProto(mlp);
  std::string bytes;
  ASSERT_TRUE(net.SerializeToString(&bytes));
  proto::Network parsed;
  ASSERT_TRUE(parsed.ParseFromString(bytes));
  util::Result<Mlp> built = MlpFromProto(parsed);
  ASSERT_TRUE(built.ok()) << built.error().message();
  const Mlp back = std::move(built).value();
  ASSERT_TRUE(back.SameArchitecture(mlp));
  ASSERT_EQ(back.num_params(), mlp.num_params());
  EXPECT_EQ(
      std::memcmp(back.params().data(), mlp.params().data(), mlp.num_params() * sizeof(float)), 0);
  EXPECT_EQ(back.output_scale(), mlp.output_scale());
  EXPECT_EQ(back.output_bias(), mlp.output_bias());
  EXPECT_EQ(back.layer(2).activation, Activation::kTanh);
  EXPECT_EQ(net.format_version(), wire::kNetworkFormatVersion);
}

// An anchored actor travels as version 2 with its mask; a version-1 reader would refuse
// it rather than run it as a plain network. Plain networks stay version 1.
TEST(NetworkCodecTest, AnchoredNetworkRoundTripsAsVersionTwo) {
  std::mt19937_64 rng(5);
  Mlp mlp({.input_size = 9,
           .hidden = {8},
           .output_size = 6,
           .output_activation = Activation::kTanh,
           .output_scale = std::vector<float>(6, 1.0f),
           .output_bias = std::vector<float>(6, 0.0f),
           .anchor_keep = {0, 0, 0, 1, 1, 1, 0, 0, 0}});
  mlp.Initialize(rng, 3e-3f);
  const proto::Network net = MlpToProto(mlp);
  EXPECT_EQ(net.format_version(), wire::kAnchoredNetworkFormatVersion);
  util::Result<Mlp> built = MlpFromProto(net);
  ASSERT_TRUE(built.ok()) << built.error().message();
  const Mlp back = std::move(built).value();
  EXPECT_TRUE(back.anchored());
  EXPECT_EQ(back.anchor_keep(), mlp.anchor_keep());
  EXPECT_TRUE(back.SameArchitecture(mlp));
  EXPECT_EQ(MlpToProto(MakeActor()).format_version(), wire::kNetworkFormatVersion);

  proto::Network no_mask = net;
  no_mask.clear_anchor_keep();
  const util::Result<Mlp> unmasked = MlpFromProto(no_mask);
  ASSERT_FALSE(unmasked.ok());
  EXPECT_NE(unmasked.error().message().find("needs anchor_keep"), std::string::npos)
      << unmasked.error().message();
  proto::Network v1_with_mask = net;
  v1_with_mask.set_format_version(wire::kNetworkFormatVersion);
  EXPECT_FALSE(MlpFromProto(v1_with_mask).ok());
  proto::Network short_mask = net;
  short_mask.mutable_anchor_keep()->RemoveLast();
  EXPECT_FALSE(MlpFromProto(short_mask).ok());
  proto::Network odd_mask = net;
  odd_mask.set_anchor_keep(0, 0.5f);
  EXPECT_FALSE(MlpFromProto(odd_mask).ok());
  odd_mask.set_anchor_keep(0, std::nanf(""));
  EXPECT_FALSE(MlpFromProto(odd_mask).ok());
}

TEST(NetworkCodecTest, ValidatedBuildMatchesCheckedBuild) {
  const proto::Network net = MlpToProto(MakeActor());
  util::Result<Mlp> built = MlpFromProto(net);
  ASSERT_TRUE(built.ok()) << built.error().message();
  const Mlp checked = std::move(built).value();
  const Mlp trusted = MlpFromValidatedProto(net);
  ASSERT_TRUE(trusted.SameArchitecture(checked));
  EXPECT_EQ(std::memcmp(trusted.params().data(), checked.params().data(),
                        checked.num_params() * sizeof(float)),
            0);
}

void ExpectRefused(const proto::Network& net, const std::string& fragment) {
  const util::Result<Mlp> out = MlpFromProto(net);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.error().code(), util::ErrorCode::kBadInput);
  EXPECT_NE(out.error().message().find(fragment), std::string::npos) << out.error().message();
  EXPECT_EQ(out.error().message().rfind("invalid network: ", 0), 0u) << out.error().message();
}

TEST(NetworkCodecTest, RefusesUnknownFormatVersion) {
  proto::Network net = MlpToProto(MakeActor());
  net.set_format_version(3);
  ExpectRefused(net, "invalid network: network format_version 3 is not known");
}

TEST(NetworkCodecTest, RefusesInconsistentShapes) {
  proto::Network net = MlpToProto(MakeActor());
  net.mutable_layers(1)->set_inputs(15);
  ExpectRefused(net, "layer 1");
  net = MlpToProto(MakeActor());
  net.mutable_layers(0)->mutable_weights()->RemoveLast();
  ExpectRefused(net, "weights");
  net = MlpToProto(MakeActor());
  net.mutable_layers(2)->mutable_biases()->Add(0.0f);
  ExpectRefused(net, "biases");
  net = MlpToProto(MakeActor());
  net.mutable_output_scale()->RemoveLast();
  ExpectRefused(net, "output scale");
  net = MlpToProto(MakeActor());
  net.mutable_layers(0)->set_activation(proto::ACTIVATION_UNSPECIFIED);
  ExpectRefused(net, "activation");
  net = MlpToProto(MakeActor());
  net.set_input_size(0);
  ExpectRefused(net, "input_size");
}

TEST(NetworkCodecTest, RefusesNonFiniteValues) {
  proto::Network net = MlpToProto(MakeActor());
  net.mutable_layers(1)->set_weights(5, std::nanf(""));
  ExpectRefused(net, "non-finite");
  net = MlpToProto(MakeActor());
  net.mutable_layers(0)->set_biases(0, INFINITY);
  ExpectRefused(net, "non-finite");
}

}  // namespace
}  // namespace softarm::nn
