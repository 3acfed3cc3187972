#include "libs/agent/policy_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <random>

#include "libs/agent/rollout.h"
#include "libs/nn/network_io.h"

namespace softarm::agent {
namespace {

proto::Network SmallActor() {
  nn::Mlp actor = MakeActor(env::kObsDim, env::kActionDim, {8});
  std::mt19937_64 rng(3);
  actor.Initialize(rng, 0.003f);
  return nn::MlpToProto(actor);
}

TEST(PolicyFileTest, RawExportHasNoReportAndMatchesTheFieldsSetByHand) {
  const proto::Network actor = SmallActor();
  const proto::PolicyEnvironment environment = ToProto(env::EnvSettings{});
  const proto::PolicyFile file = MakePolicyFile(actor, environment, {.run_id = "export"});
  EXPECT_FALSE(file.has_report());
  proto::PolicyFile by_hand;
  by_hand.set_format_version(kPolicyFileFormatVersion);
  *by_hand.mutable_actor() = actor;
  *by_hand.mutable_environment() = environment;
  by_hand.set_run_id("export");
  EXPECT_EQ(file.SerializeAsString(), by_hand.SerializeAsString()) << "file format unchanged";
  std::string error;
  EXPECT_TRUE(CheckPolicyFile(file, &error).has_value()) << error;
}

TEST(PolicyFileTest, OriginSurvivesSaveAndLoad) {
  proto::EvaluationReport report;
  report.set_score(12.5);
  report.set_is_best(true);
  const proto::PolicyFile file = MakePolicyFile(SmallActor(), ToProto(env::EnvSettings{}),
                                                {.policy_version = 7,
                                                 .updates = 600,
                                                 .report = report,
                                                 .run_id = "run1",
                                                 .saved_time_ns = 42});
  std::string name = "softarm_policy_file_";
  name += std::to_string(::getpid());
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::string error;
  ASSERT_TRUE(SavePolicyFile(path, file, &error)) << error;
  auto loaded = LoadPolicyFile(path, &error);
  std::filesystem::remove(path);
  ASSERT_TRUE(loaded.has_value()) << error;
  EXPECT_EQ(loaded->file.policy_version(), 7u);
  EXPECT_EQ(loaded->file.updates(), 600u);
  EXPECT_DOUBLE_EQ(loaded->file.report().score(), 12.5);
  EXPECT_TRUE(loaded->file.report().is_best());
  EXPECT_EQ(loaded->file.run_id(), "run1");
  EXPECT_EQ(loaded->file.saved_time_ns(), 42);
}

}  // namespace
}  // namespace softarm::agent
