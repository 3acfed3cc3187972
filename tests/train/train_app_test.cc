// `softarm train`'s app in this process: the run folder, the children (small shell
// scripts standing in for the services), the stop conditions and the summary, over the
// in-process transport. The real children run in tests/e2e and tests/cli/train_pty_test.
#include "services/train/train_app.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "libs/policy/policy_file.h"
#include "libs/util/atomic_file.h"
#include "services/common/process_identity.h"
#include "services/common/run_lock.h"
#include "tests/services/app_test_support.h"

namespace softarm::train {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using services::testing::RunningApp;
using services::testing::SmallRun;

constexpr char kRunsUntilStopped[] = "trap 'exit 0' TERM\nwhile :; do sleep 0.05; done\n";

// A run of one worker with stand-in children: each script prints its command line to its
// log, then runs `body`.
class TrainAppTest : public ::testing::Test {
 protected:
  TrainAppTest() : participant_(run_.Join()) {
    services::RunConfig& c = run_.config();
    c.train.workers = 1;
    c.train.budget_seconds = 1;
    c.train.budget_env_steps = 0;
    c.train.stop_at_paper_bars = false;
    c.train.stop_at_precision_goal = false;
    c.train.max_restarts = 0;
    bin_dir_ = fs::path(c.run_root) / "bin";
    fs::create_directories(bin_dir_);
    for (const char* name : {"softarm-learner", "softarm-evaluator", "softarm-worker"}) {
      Child(name, kRunsUntilStopped);
    }
    options_.plots = false;
    options_.bin_dir = bin_dir_.string();
    options_.stop_grace = 5000ms;
    options_.out = &out_;
    options_.err = &err_;
  }

  void Child(const std::string& binary, const std::string& body) {
    const fs::path path = bin_dir_ / binary;
    std::ofstream(path) << "#!/bin/sh\necho \"$0 $*\"\n" << body;
    fs::permissions(path, fs::perms::owner_all);
  }

  std::string Log(const std::string& name) const {
    std::ifstream in(run_.dir() / "logs" / (name + ".log"));
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  bool Printed(const std::string& line) const {
    std::istringstream in(out_.str());
    for (std::string l; std::getline(in, l);) {
      if (l == line) return true;
    }
    return false;
  }

  // A best policy of the run's architecture, as the evaluator would have saved it.
  void WriteBestPolicy(std::uint64_t version) {
    proto::EvaluationReport report;
    report.set_policy_version(version);
    report.set_score(0.5);
    report.set_position_success_rate(0.75);
    const proto::PolicyFile file = policy::MakePolicyFile(
        run_.Weights(version).actor(), policy::ToProto(run_.config().trainer.env),
        {.policy_version = version, .report = report, .run_id = run_.config().run_id});
    fs::create_directories(run_.dir());
    const util::Status saved =
        policy::SavePolicyFile((run_.dir() / "best_policy.pb").string(), file);
    ASSERT_TRUE(saved.ok()) << saved.error().message();
  }

  SmallRun run_;
  std::unique_ptr<transport::Participant> participant_;
  fs::path bin_dir_;
  TrainAppOptions options_;
  std::ostringstream out_, err_;
};

TEST_F(TrainAppTest, WritesTheRunFolderAndStartsEveryChildWithItsArguments) {
  TrainApp app(run_.config(), options_, *participant_);
  app.Run();
  const std::string config_path = (run_.dir() / "config.txt").string();
  EXPECT_TRUE(fs::exists(config_path));
  EXPECT_TRUE(fs::is_directory(run_.dir() / "plots"));
  EXPECT_NE(Log("learner").find("softarm-learner --config " + config_path), std::string::npos)
      << Log("learner");
  EXPECT_NE(Log("evaluator").find("softarm-evaluator --config " + config_path), std::string::npos);
  EXPECT_NE(
      Log("worker-0").find("--config " + config_path + " --worker.id worker-0 --worker.index 0"),
      std::string::npos)
      << Log("worker-0");
  EXPECT_EQ(out_.str().rfind("softarm train: run " + run_.config().run_id + " (preset ", 0), 0u)
      << out_.str();
}

TEST_F(TrainAppTest, TimeBudgetWithABestPolicyOnDiskEndsAsBudgetAndExitsZero) {
  WriteBestPolicy(7);
  TrainApp app(run_.config(), options_, *participant_);
  EXPECT_EQ(app.Run(), 0) << out_.str();
  EXPECT_NE(out_.str().find("softarm train: time budget reached after 1 s; stopping the "
                            "processes\n"),
            std::string::npos)
      << out_.str();
  EXPECT_TRUE(Printed("result=budget")) << out_.str();
  EXPECT_TRUE(Printed("best_version=7"));
  EXPECT_TRUE(Printed("best_score=0.5"));
  EXPECT_TRUE(Printed("best_policy=" + (run_.dir() / "best_policy.pb").string()));
  EXPECT_TRUE(Printed("restarts=0"));
  ASSERT_TRUE(app.summary());
  EXPECT_TRUE(app.summary()->failures.empty());
  EXPECT_GE(app.summary()->elapsed_s, 1.0);
}

TEST_F(TrainAppTest, FinishingWithoutABestPolicyFailsTheRun) {
  TrainApp app(run_.config(), options_, *participant_);
  EXPECT_EQ(app.Run(), 1);
  EXPECT_TRUE(Printed("result=failed")) << out_.str();
  EXPECT_TRUE(Printed("failure=no best policy was written"));
  EXPECT_TRUE(Printed("best_policy=(none)"));
}

TEST_F(TrainAppTest, AChildWithABadConfigurationStopsAndFailsTheRun) {
  Child("softarm-learner", "exit 2\n");
  run_.config().train.budget_seconds = 60;  // the failure, not the budget, ends it
  TrainApp app(run_.config(), options_, *participant_);
  EXPECT_EQ(app.Run(), 1);
  EXPECT_NE(out_.str().find("softarm train: learner exited with status 2 (bad configuration"),
            std::string::npos)
      << out_.str();
  EXPECT_NE(out_.str().find("softarm train: a process failed after "), std::string::npos);
  EXPECT_TRUE(Printed("result=failed"));
  ASSERT_TRUE(app.summary());
  const std::vector<std::string>& failures = app.summary()->failures;
  ASSERT_FALSE(failures.empty());
  EXPECT_EQ(failures.front().rfind("learner exited with status 2", 0), 0u) << failures.front();
  EXPECT_LT(app.summary()->elapsed_s, 30);
}

TEST_F(TrainAppTest, StopEndsTheRunAsStoppedWithExit130AndNoMissingPolicyFailure) {
  run_.config().train.budget_seconds = 60;
  int code = -1;
  {
    RunningApp<TrainApp> app(run_.config(), options_, *participant_);
    std::this_thread::sleep_for(300ms);
    code = app.Join();
    ASSERT_TRUE(app.app().summary());
    EXPECT_TRUE(app.app().summary()->failures.empty());
  }
  EXPECT_EQ(code, 130);
  EXPECT_NE(out_.str().find("softarm train: stopped by the user after "), std::string::npos)
      << out_.str();
  EXPECT_TRUE(Printed("result=stopped"));
}

TEST_F(TrainAppTest, ARunWithARunningLearnerIsRefusedBeforeAnythingIsWritten) {
  std::string error;
  fs::create_directories(run_.dir());
  std::optional<services::RunLock> held = services::RunLock::Acquire(
      run_.dir().string(), "learner", services::MakeProcessIdentity("learner", "learner"), &error);
  ASSERT_TRUE(held) << error;
  TrainApp app(run_.config(), options_, *participant_);
  EXPECT_EQ(app.Run(), 1);
  EXPECT_NE(err_.str().find("already has a running learner"), std::string::npos) << err_.str();
  EXPECT_FALSE(fs::exists(run_.dir() / "config.txt"));
  EXPECT_FALSE(app.summary());
  EXPECT_EQ(out_.str(), "");
}

TEST(PrepareTrainConfigTest, MakesARunIdUnlessOneIsSet) {
  services::RunConfig config;
  config.run_id = "given";
  ASSERT_FALSE(PrepareTrainConfig(config, {.sets_run_id = true}));
  EXPECT_EQ(config.run_id, "given");
  ASSERT_FALSE(PrepareTrainConfig(config, {}));
  EXPECT_TRUE(std::regex_match(config.run_id, std::regex("run_[0-9]{8}_[0-9]{6}")))
      << config.run_id;
}

TEST(PrepareTrainConfigTest, LoopbackOnlyIsOnUnlessSet) {
  services::RunConfig config;
  config.transport.loopback_only = false;
  ASSERT_FALSE(PrepareTrainConfig(config, {.sets_loopback_only = true}));
  EXPECT_FALSE(config.transport.loopback_only);
  ASSERT_FALSE(PrepareTrainConfig(config, {}));
  EXPECT_TRUE(config.transport.loopback_only);
}

TEST(PrepareTrainConfigTest, MakesTheRunRootAbsolute) {
  services::RunConfig config;
  config.run_root = "some/runs";
  ASSERT_FALSE(PrepareTrainConfig(config, {}));
  EXPECT_EQ(config.run_root, (fs::current_path() / "some/runs").string());
}

TEST(PrepareTrainConfigTest, SecurityRefusesAFixedIdentity) {
  services::RunConfig config;
  config.security.identity = "learner";
  const std::optional<std::string> problem =
      PrepareTrainConfig(config, {.security_dir = "/nonexistent/security"});
  ASSERT_TRUE(problem);
  EXPECT_TRUE(config.security.enabled);
  EXPECT_EQ(config.security.dir, "/nonexistent/security");
  EXPECT_EQ(problem->rfind("security.identity: must be empty for softarm train", 0), 0u)
      << *problem;
}

TEST(PrepareTrainConfigTest, SecureWorkersOnAnotherVendorAreRefusedButTheSameVendorIsNot) {
  services::RunConfig config;
  config.transport.backend = transport::Backend::kCycloneDds;
  config.train.worker_dds = "fastdds";
  const std::optional<std::string> problem =
      PrepareTrainConfig(config, {.security_dir = "/nonexistent/security"});
  ASSERT_TRUE(problem);
  EXPECT_EQ(problem->rfind("train.worker_dds: DDS Security between Fast DDS 2.9 and Cyclone", 0),
            0u)
      << *problem;
  config.train.worker_dds = "cyclonedds";
  const std::optional<std::string> same =
      PrepareTrainConfig(config, {.security_dir = "/nonexistent/security"});
  ASSERT_TRUE(same);  // the identities are still missing, but the vendors are not the problem
  EXPECT_EQ(same->find("train.worker_dds"), std::string::npos) << *same;
}

TEST(PrepareTrainConfigTest, SecurityNamesTheRoleWhoseFilesAreMissing) {
  services::RunConfig config;
  const std::optional<std::string> problem =
      PrepareTrainConfig(config, {.security_dir = "relative/security"});
  ASSERT_TRUE(problem);
  EXPECT_EQ(config.security.dir, (fs::current_path() / "relative/security").string());
  EXPECT_NE(problem->find("(needed by learner)"), std::string::npos) << *problem;
}

}  // namespace
}  // namespace softarm::train
