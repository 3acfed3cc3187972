// Policy files: MakePolicyFile's fields, save/load round trip, and every refusal of
// CheckPolicyFile.
#include "libs/policy/policy_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include "libs/nn/network_codec.h"
#include "libs/util/frame.h"
#include "libs/wire/limits.h"
#include "tests/support/result_testing.h"

namespace softarm::policy {
namespace {

proto::Network SmallActor(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  nn::Mlp actor({.input_size = env::kObsDim,
                 .hidden = {8},
                 .output_size = env::kActionDim,
                 .output_activation = nn::Activation::kTanh});
  actor.Initialize(rng, 3e-3f);
  return nn::MlpToProto(actor);
}

proto::PolicyFile GoodFile() {
  proto::PolicyFile file;
  file.set_format_version(wire::kPolicyFileFormatVersion);
  *file.mutable_actor() = SmallActor(5);
  *file.mutable_environment() = ToProto(env::EnvSettings{});
  file.set_policy_version(4);
  return file;
}

using testing_support::Keep;

void ExpectRefused(const proto::PolicyFile& file, const std::string& fragment) {
  std::string error;
  EXPECT_FALSE(Keep(CheckPolicyFile(file), &error).ok());
  EXPECT_NE(error.find(fragment), std::string::npos) << error;
}

// The actuation a policy was trained for travels with it; a crafted file with a short
// per-chamber list, a NaN or an absurd operator count is refused, naming what.
TEST(PolicyFileTest, TheActuationTravelsAndCraftedActuationIsRefused) {
  env::EnvSettings s;
  s.actuation.dead_time_steps = actuation::Uniform(2.0);
  s.actuation.lag_steps = {4.5, 5, 5.5, 6, 6.5, 5.2};
  s.actuation.hysteresis_mm = actuation::Uniform(1.2);
  s.actuation.max_command_step_mm = 4.0;
  proto::PolicyFile file = GoodFile();
  *file.mutable_environment() = ToProto(s);
  std::string error;
  const auto loaded = Keep(CheckPolicyFile(file), &error);
  ASSERT_TRUE(loaded.ok()) << error;
  EXPECT_EQ(loaded->env.actuation, s.actuation);
  EXPECT_FALSE(ToProto(env::EnvSettings{}).has_actuation()) << "ideal stays implicit";

  proto::PolicyFile short_list = file;
  short_list.mutable_environment()->mutable_actuation()->mutable_lag_steps()->RemoveLast();
  ExpectRefused(short_list, "actuation");
  proto::PolicyFile nan = file;
  nan.mutable_environment()->mutable_actuation()->set_hysteresis_mm(3, std::nan(""));
  ExpectRefused(nan, "actuation.hysteresis_mm");
  proto::PolicyFile operators = file;
  operators.mutable_environment()->mutable_actuation()->set_hysteresis_operators(4000000000u);
  ExpectRefused(operators, "actuation.hysteresis_operators");
}

TEST(PolicyFileTest, RawExportHasNoReportAndMatchesTheFieldsSetByHand) {
  const proto::Network actor = SmallActor(3);
  const proto::PolicyEnvironment environment = ToProto(env::EnvSettings{});
  const proto::PolicyFile file = MakePolicyFile(actor, environment, {.run_id = "export"});
  EXPECT_FALSE(file.has_report());
  proto::PolicyFile by_hand;
  by_hand.set_format_version(wire::kPolicyFileFormatVersion);
  *by_hand.mutable_actor() = actor;
  *by_hand.mutable_environment() = environment;
  by_hand.set_run_id("export");
  EXPECT_EQ(file.SerializeAsString(), by_hand.SerializeAsString()) << "file format unchanged";
  std::string error;
  EXPECT_TRUE(Keep(CheckPolicyFile(file), &error).ok()) << error;
}

TEST(PolicyFileTest, OriginSurvivesSaveAndLoad) {
  proto::EvaluationReport report;
  report.set_score(12.5);
  report.set_is_best(true);
  const proto::PolicyFile file = MakePolicyFile(SmallActor(3), ToProto(env::EnvSettings{}),
                                                {.policy_version = 7,
                                                 .updates = 600,
                                                 .report = report,
                                                 .run_id = "run1",
                                                 .saved_time_ns = 42});
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("wire_policy_origin_" + std::to_string(::getpid()) + ".pb"))
                               .string();
  std::string error;
  ASSERT_TRUE(Keep(SavePolicyFile(path, file), &error)) << error;
  auto loaded = Keep(LoadPolicyFile(path), &error);
  std::filesystem::remove(path);
  ASSERT_TRUE(loaded.ok()) << error;
  EXPECT_EQ(loaded->file.policy_version(), 7u);
  EXPECT_EQ(loaded->file.updates(), 600u);
  EXPECT_DOUBLE_EQ(loaded->file.report().score(), 12.5);
  EXPECT_TRUE(loaded->file.report().is_best());
  EXPECT_EQ(loaded->file.run_id(), "run1");
  EXPECT_EQ(loaded->file.saved_time_ns(), 42);
}

TEST(PolicyFileTest, SaveThenLoadRoundTrips) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "wire_policy_file_test.pb").string();
  std::string error;
  ASSERT_TRUE(Keep(SavePolicyFile(path, GoodFile()), &error)) << error;
  auto loaded = Keep(LoadPolicyFile(path), &error);
  ASSERT_TRUE(loaded.ok()) << error;
  EXPECT_EQ(loaded->actor.input_size(), env::kObsDim);
  EXPECT_EQ(loaded->actor.output_size(), env::kActionDim);
  EXPECT_EQ(loaded->file.policy_version(), 4u);
  EXPECT_EQ(loaded->file.SerializeAsString(), GoodFile().SerializeAsString());
  std::filesystem::remove(path);
}

TEST(PolicyFileTest, WrongVersionIsRefused) {
  auto file = GoodFile();
  file.set_format_version(wire::kPolicyFileFormatVersion + 1);
  ExpectRefused(file, "policy file format_version 2 is not supported (expected 1)");
  file = GoodFile();
  file.mutable_actor()->set_format_version(wire::kNetworkFormatVersion + 1);
  ExpectRefused(file, "policy file actor: invalid network: network format_version 2");
}

TEST(PolicyFileTest, WrongWidthsAndNonFiniteActorsAreRefused) {
  auto file = GoodFile();
  file.mutable_actor()->mutable_layers(0)->mutable_weights()->RemoveLast();
  ExpectRefused(file, "policy file actor: invalid network: layer 0: ");
  file = GoodFile();
  file.mutable_actor()->mutable_layers(1)->set_biases(0, std::nanf(""));
  ExpectRefused(file, "non-finite weight or bias");
  std::mt19937_64 rng(1);
  nn::Mlp wide({.input_size = env::kObsDim + 1, .hidden = {4}, .output_size = env::kActionDim});
  wide.Initialize(rng, 3e-3f);
  file = GoodFile();
  *file.mutable_actor() = nn::MlpToProto(wide);
  ExpectRefused(file, "must map 9 observations (layout error,previous_action) to 6 actions");
}

TEST(PolicyFileTest, MissingEnvironmentIsRefused) {
  auto file = GoodFile();
  file.clear_environment();
  ExpectRefused(file, "no environment settings");
}

TEST(PolicyFileTest, DamagedFileIsRefusedWithItsPath) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "wire_policy_file_damaged.pb").string();
  { std::ofstream(path) << "\xff\xff not a policy"; }
  std::string error;
  EXPECT_FALSE(Keep(LoadPolicyFile(path), &error).ok());
  EXPECT_EQ(error.rfind(path + ": not a framed softarm policy file", 0), 0u) << error;
  std::filesystem::remove(path);
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (name + "_" + std::to_string(::getpid()) + ".pb"))
      .string();
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// The probe: half of 220 corrupted-but-parsable files played silently. Now
// every single-byte change anywhere in the file, and every truncation, is refused.
TEST(PolicyFileTest, EveryCorruptedByteAndEveryTruncationIsRefused) {
  const std::string path = TempPath("wire_policy_corrupt");
  std::string error;
  ASSERT_TRUE(Keep(SavePolicyFile(path, GoodFile()), &error)) << error;
  std::ifstream in(path, std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(good.size(), kPolicyFrameHeaderBytes);
  std::mt19937_64 rng(13);
  int refused = 0, tried = 0;
  for (std::size_t i = 0; i < good.size(); ++i) {
    std::string bad = good;
    bad[i] = static_cast<char>(bad[i] ^ (1 + rng() % 255));
    WriteBytes(path, bad);
    ++tried;
    refused += !Keep(LoadPolicyFile(path), &error).ok();
  }
  for (std::size_t n = 0; n < good.size(); n += 7) {
    WriteBytes(path, good.substr(0, n));
    ++tried;
    refused += !Keep(LoadPolicyFile(path), &error).ok();
  }
  WriteBytes(path, good + "x");
  ++tried;
  refused += !Keep(LoadPolicyFile(path), &error).ok();
  EXPECT_EQ(refused, tried);
  WriteBytes(path, good);
  EXPECT_TRUE(Keep(LoadPolicyFile(path), &error).ok()) << error;
  std::filesystem::remove(path);
}

TEST(PolicyFileTest, UnframedFileOfTheOldFormatIsRefusedWithAClearMessage) {
  const std::string path = TempPath("wire_policy_unframed");
  WriteBytes(path, GoodFile().SerializeAsString());
  std::string error;
  EXPECT_FALSE(Keep(LoadPolicyFile(path), &error).ok());
  EXPECT_NE(error.find("written before the frame"), std::string::npos) << error;
  std::filesystem::remove(path);
}

// The layout of policy_file.h, written out field by field: the reader reads it and the
// writer writes exactly it.
TEST(PolicyFileTest, AFileOfTheDocumentedLayoutLoadsAndIsWhatTheWriterWrites) {
  const std::string message = GoodFile().SerializeAsString();
  const std::uint64_t length = message.size();
  std::string rest(reinterpret_cast<const char*>(&length), sizeof(length));
  rest += message;
  const std::uint32_t version = 1, crc = util::Crc32(rest);
  std::string by_hand = "SAPOLI\r\n";
  by_hand.append(reinterpret_cast<const char*>(&version), sizeof(version));
  by_hand.append(reinterpret_cast<const char*>(&crc), sizeof(crc));
  by_hand += rest;

  const std::string path = TempPath("policy_by_hand");
  WriteBytes(path, by_hand);
  std::string error;
  const auto loaded = Keep(LoadPolicyFile(path), &error);
  ASSERT_TRUE(loaded.ok()) << error;
  EXPECT_EQ(loaded->file.policy_version(), 4u);
  ASSERT_TRUE(Keep(SavePolicyFile(path, GoodFile()), &error)) << error;
  std::ifstream in(path, std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()),
            by_hand);
  std::filesystem::remove(path);
}

TEST(PolicyFileTest, ACheckpointIsRefusedAsForeign) {
  const std::string path = TempPath("policy_checkpoint_magic");
  std::string bytes = FramePolicyFile(GoodFile().SerializeAsString());
  std::memcpy(bytes.data(), "SACKPT\r\n", 8);
  WriteBytes(path, bytes);
  std::string error;
  EXPECT_FALSE(Keep(LoadPolicyFile(path), &error).ok());
  EXPECT_EQ(error, path +
                       ": not a framed softarm policy file (it does not start with the SAPOLI "
                       "magic; files written before the frame was introduced are refused: "
                       "pull or export the policy again)");
  std::filesystem::remove(path);
}

TEST(PolicyFileTest, GeometryOutOfBoundsIsRefused) {
  auto file = GoodFile();
  file.mutable_environment()->mutable_arm()->set_connector_mm(1e308);
  ExpectRefused(file, "environment arm.connector_mm");
  file = GoodFile();
  file.mutable_environment()->mutable_arm()->set_max_length_mm(std::nan(""));
  ExpectRefused(file, "environment arm.max_length_mm");
  file = GoodFile();
  file.mutable_environment()->set_error_scale(-1);
  ExpectRefused(file, "environment error_scale");
  file = GoodFile();
  file.mutable_environment()->set_max_increment_mm(1e6);
  ExpectRefused(file, "environment max_increment_mm");
}

TEST(PolicyFileTest, DevicesFoldersAndHugeFilesAreRefusedBeforeReading) {
  std::string error;
  EXPECT_FALSE(Keep(LoadPolicyFile("/dev/zero"), &error).ok());
  EXPECT_NE(error.find("not a regular file"), std::string::npos) << error;
  EXPECT_FALSE(Keep(LoadPolicyFile(std::filesystem::temp_directory_path().string()), &error));
  EXPECT_NE(error.find("not a regular file"), std::string::npos) << error;
  const std::string path = TempPath("wire_policy_huge");
  {
    std::ofstream out(path, std::ios::binary);
    out.seekp(static_cast<std::streamoff>(wire::kMaxPolicyFileBytes));
    out << 'x';  // sparse: one byte past the cap
  }
  EXPECT_FALSE(Keep(LoadPolicyFile(path), &error).ok());
  EXPECT_NE(error.find("more than the"), std::string::npos) << error;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace softarm::policy

namespace softarm::policy {
namespace {

TEST(PolicyFileLayoutTest, TheObservationLayoutTravelsInTheFile) {
  env::EnvSettings s;
  s.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kPreviousAction,
                          env::ObsBlock::kLengths, env::ObsBlock::kTargetVelocity};
  s.observation.velocity_scale = 0.25;
  const proto::PolicyEnvironment p = ToProto(s);
  ASSERT_EQ(p.observation_size(), 4);
  EXPECT_EQ(p.observation(2), proto::OBSERVATION_BLOCK_LENGTHS);
  const env::EnvSettings back = FromProto(p);
  EXPECT_EQ(back.observation.blocks, s.observation.blocks);
  EXPECT_EQ(back.observation.velocity_scale, 0.25);
  // The paper's layout stays implicit: an old file (no layout) reads as the paper's.
  EXPECT_EQ(ToProto(env::EnvSettings{}).observation_size(), 0);
  env::EnvSettings wide;
  wide.observation.blocks = {env::ObsBlock::kLengths};
  EXPECT_TRUE(env::IsPaperLayout(FromProto(ToProto(env::EnvSettings{}), wide).observation));
}

TEST(PolicyFileLayoutTest, TheErrorFineScaleTravelsWithItsBlockAndZeroIsRefused) {
  env::EnvSettings s;
  s.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kErrorFine};
  s.observation.error_fine_mm = 1.5;
  proto::PolicyFile file;
  file.set_format_version(wire::kPolicyFileFormatVersion);
  nn::Mlp six({.input_size = 6, .hidden = {4}, .output_size = env::kActionDim});
  *file.mutable_actor() = nn::MlpToProto(six);
  *file.mutable_environment() = ToProto(s);
  EXPECT_EQ(file.environment().error_fine_mm(), 1.5);
  EXPECT_EQ(FromProto(file.environment()).observation.error_fine_mm, 1.5);
  std::string error;
  EXPECT_TRUE(Keep(CheckPolicyFile(file), &error).ok()) << error;
  // A file that has the block but not its scale would feed the policy inf/NaN.
  file.mutable_environment()->clear_error_fine_mm();
  EXPECT_FALSE(Keep(CheckPolicyFile(file), &error).ok());
  EXPECT_NE(error.find("error_fine_mm"), std::string::npos) << error;
  // Without the block the field stays unset.
  s.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kLengths};
  EXPECT_EQ(ToProto(s).error_fine_mm(), 0.0);
}

TEST(PolicyFileLayoutTest, AnActorMustMatchItsLayoutAndUnknownBlocksAreRefused) {
  env::EnvSettings s;
  s.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kLengths,
                          env::ObsBlock::kTargetVelocity};
  proto::PolicyFile file;
  file.set_format_version(wire::kPolicyFileFormatVersion);
  nn::Mlp nine({.input_size = 9, .hidden = {4}, .output_size = env::kActionDim});
  *file.mutable_actor() = nn::MlpToProto(nine);
  *file.mutable_environment() = ToProto(s);
  std::string error;
  EXPECT_FALSE(Keep(CheckPolicyFile(file), &error).ok());
  EXPECT_NE(error.find("must map 12 observations (layout error,lengths,target_velocity)"),
            std::string::npos)
      << error;
  nn::Mlp twelve({.input_size = 12, .hidden = {4}, .output_size = env::kActionDim});
  *file.mutable_actor() = nn::MlpToProto(twelve);
  EXPECT_TRUE(Keep(CheckPolicyFile(file), &error).ok()) << error;
  file.mutable_environment()->add_observation(static_cast<proto::ObservationBlock>(42));
  EXPECT_FALSE(Keep(CheckPolicyFile(file), &error).ok());
  EXPECT_NE(error.find("unknown block"), std::string::npos) << error;
}

}  // namespace
}  // namespace softarm::policy
