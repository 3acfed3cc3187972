// `softarm drive`, `softarm rig ...` and `softarm calibrate --rig` run in this process
// (CliApp) against a fake rig on the in-process transport (tests/services/fake_rig.h):
// what is recorded, the exit codes and result= lines when the rig faults, is e-stopped,
// falls silent or serves another client, and the refusals of bad flags.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "libs/agent/rollout.h"
#include "libs/calib/calibration.h"
#include "libs/env/env_settings.h"
#include "libs/nn/network_codec.h"
#include "libs/policy/policy_file.h"
#include "services/cli/cli_app.h"
#include "services/common/rig_client.h"
#include "tests/services/fake_rig.h"

namespace softarm {
namespace {

namespace fs = std::filesystem;
using services::testing::FakeRig;
using services::testing::FakeRigSettings;

struct Outcome {
  int code = -1;
  std::string out;
  std::string err;
};

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream s(text);
  std::string line;
  while (std::getline(s, line)) lines.push_back(line);
  return lines;
}

std::vector<std::string> Fields(const std::string& row) {
  std::vector<std::string> out;
  std::stringstream s(row);
  std::string f;
  while (std::getline(s, f, ',')) out.push_back(f);
  if (!row.empty() && row.back() == ',') out.push_back("");
  return out;
}

// CSV columns of drive's --out (drive_command.cc kCsvHeader).
constexpr int kColumns = 28;
constexpr int kC1 = 5, kA1 = 11, kX = 17, kModelX = 20, kError = 23, kModelError = 24, kStatus = 27;

class DriveRigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    run_id_ = "d" + std::to_string(::getpid()) + "_";
    for (char c : name) run_id_ += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    run_id_ = run_id_.substr(0, 60);
    dir_ = fs::temp_directory_path() / ("drive_rig_test_" + run_id_);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    policy_ = (dir_ / "policy.pb").string();
    // A small random actor in a valid policy file: drive must run any valid file.
    nn::Mlp actor = agent::MakeActor(env::kObsDim, env::kActionDim, {16});
    std::mt19937_64 rng(7);
    actor.Initialize(rng, 0.3f);
    proto::PolicyFile file;
    file.set_format_version(wire::kPolicyFileFormatVersion);
    *file.mutable_actor() = nn::MlpToProto(actor);
    *file.mutable_environment() = policy::ToProto(env::EnvSettings{});
    file.set_run_id("drive-test");
    const util::Status saved = policy::SavePolicyFile(policy_, file);
    ASSERT_TRUE(saved.ok()) << saved.error().message();
  }
  void TearDown() override { fs::remove_all(dir_); }

  FakeRigSettings RigSettings() const {
    FakeRigSettings s;
    s.transport.backend = transport::Backend::kInProcess;
    s.transport.run_id = run_id_;
    return s;
  }
  std::string Net() const { return " --run.id " + run_id_ + " --transport.dds inprocess"; }

  Outcome Run(const std::string& args) {
    std::vector<std::string> words = {"softarm"};
    std::stringstream s(args);
    for (std::string w; s >> w;) words.push_back(w);
    std::vector<char*> argv;
    for (std::string& w : words) argv.push_back(w.data());
    ::testing::internal::CaptureStdout();
    ::testing::internal::CaptureStderr();
    Outcome o;
    o.code = cli::CliApp().Run(static_cast<int>(argv.size()), argv.data());
    o.out = ::testing::internal::GetCapturedStdout();
    o.err = ::testing::internal::GetCapturedStderr();
    return o;
  }

  std::vector<std::vector<std::string>> Csv(const fs::path& path) {
    std::vector<std::vector<std::string>> rows;
    const std::vector<std::string> lines = Lines(ReadAll(path));
    EXPECT_FALSE(lines.empty());
    for (size_t i = 1; i < lines.size(); ++i) rows.push_back(Fields(lines[i]));
    return rows;
  }

  std::string run_id_;
  fs::path dir_;
  std::string policy_;
};

TEST_F(DriveRigTest, OpenLoopRecordsEveryStepAndReleasesTheRig) {
  FakeRig rig(RigSettings());
  const fs::path out = dir_ / "drive.csv";
  const Outcome r = Run("drive --policy " + policy_ + " --target 162 72 307 --steps 30 --out " +
                        out.string() + Net());
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("result=ok"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("steady_state_error_mm="), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("open loop"), std::string::npos) << r.out;
  const auto rows = Csv(out);
  ASSERT_EQ(rows.size(), 30u);
  EXPECT_EQ(rig.steps(), 31u) << "30 steps and the last command that releases the rig";
  for (size_t s = 0; s < rows.size(); ++s) {
    ASSERT_EQ(rows[s].size(), static_cast<size_t>(kColumns)) << s;
    EXPECT_EQ(rows[s][0], std::to_string(s + 1));
    EXPECT_EQ(rows[s][kStatus], "ACTIVE");
    // The fake rig is the policy's own ideal arm: the measured tip is the model's, and
    // what it applied is what was sent (within the bounds, so no clamping).
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(std::stod(rows[s][kX + k]), std::stod(rows[s][kModelX + k]), 1e-3);
    }
    for (int k = 0; k < 6; ++k) EXPECT_EQ(rows[s][kA1 + k], rows[s][kC1 + k]);
    EXPECT_NEAR(std::stod(rows[s][kError]), std::stod(rows[s][kModelError]), 1e-3);
  }
  for (int i = 0; i < 200 && rig.client_active(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_FALSE(rig.client_active()) << "drive must release the rig with last=true";
}

TEST_F(DriveRigTest, ClosedLoopObservesTheMeasuredTip) {
  FakeRigSettings s = RigSettings();
  s.tip_offset = Eigen::Vector3d(15, -10, 5);  // the real arm is not the model
  FakeRig rig(s);
  const fs::path open = dir_ / "open.csv", closed = dir_ / "closed.csv";
  const std::string task = "drive --policy " + policy_ + " --target 162 72 307 --steps 5";
  ASSERT_EQ(Run(task + " --out " + open.string() + Net()).code, 0);
  for (int i = 0; i < 200 && rig.client_active(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const Outcome r = Run(task + " --closed-loop --out " + closed.string() + Net());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("closed loop"), std::string::npos);
  const auto a = Csv(open), b = Csv(closed);
  ASSERT_EQ(a.size(), 5u);
  ASSERT_EQ(b.size(), 5u);
  // Step 1 acts on the start (no measurement yet): the same command. From step 2 the
  // closed loop's policy saw the offset tip and commands differently.
  for (int k = 0; k < 6; ++k) EXPECT_EQ(a[0][kC1 + k], b[0][kC1 + k]);
  bool differs = false;
  for (int k = 0; k < 6; ++k) differs |= a[1][kC1 + k] != b[1][kC1 + k];
  EXPECT_TRUE(differs);
  // The measured error is against the measured tip, not the model's.
  EXPECT_GT(std::abs(std::stod(a[0][kError]) - std::stod(a[0][kModelError])), 1.0);
}

TEST_F(DriveRigTest, AFaultMidRunExitsOneAndTheCsvKeepsWhatHappened) {
  FakeRigSettings s = RigSettings();
  s.fault_after = 5;
  FakeRig rig(s);
  const fs::path out = dir_ / "drive.csv";
  const Outcome r = Run("drive --policy " + policy_ + " --target 162 72 307 --steps 30 --out " +
                        out.string() + Net());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.out.find("result=fault"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("driver exited with status 1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("stopped after 6 of 30 steps"), std::string::npos) << r.err;
  const auto rows = Csv(out);
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[4][kStatus], "ACTIVE");
  EXPECT_EQ(rows[5][kStatus], "ERROR");
}

TEST_F(DriveRigTest, AnEStopMidRunExitsOneWithResultEstopped) {
  FakeRigSettings s = RigSettings();
  s.estop_after = 8;
  FakeRig rig(s);
  const fs::path out = dir_ / "drive.csv";
  const Outcome r = Run("drive --policy " + policy_ + " --target 162 72 307 --steps 30 --out " +
                        out.string() + Net());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.out.find("result=estopped"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("ESTOPPED"), std::string::npos) << r.err;
  EXPECT_EQ(Csv(out).size(), 9u);
}

TEST_F(DriveRigTest, TheRigsWatchdogLettingDriveGoEndsTheRunAtOnce) {
  FakeRigSettings s = RigSettings();
  s.watchdog_after = 4;
  FakeRig rig(s);
  const fs::path out = dir_ / "drive.csv";
  const Outcome r = Run("drive --policy " + policy_ + " --target 162 72 307 --steps 30 --out " +
                        out.string() + " --timeout 5" + Net());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.out.find("result=watchdog"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("let this client go"), std::string::npos) << r.err;
  EXPECT_EQ(Csv(out).size(), 5u);
}

TEST_F(DriveRigTest, ARigThatFallsSilentIsLostAfterTheTimeout) {
  FakeRigSettings s = RigSettings();
  s.silent_after = 3;
  FakeRig rig(s);
  const fs::path out = dir_ / "drive.csv";
  const Outcome r = Run("drive --policy " + policy_ + " --target 162 72 307 --steps 30 --out " +
                        out.string() + " --timeout 0.3" + Net());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.out.find("result=lost"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("did not answer client_seq 3 within 300 ms"), std::string::npos) << r.err;
  EXPECT_EQ(Csv(out).size(), 4u);
}

TEST_F(DriveRigTest, NoRigExitsOneBeforeCommandingAnything) {
  const fs::path out = dir_ / "drive.csv";
  const Outcome r = Run("drive --policy " + policy_ + " --target 162 72 307 --out " + out.string() +
                        " --timeout 0.2" + Net());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.out.find("result=lost"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("no rig answered"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(DriveRigTest, BadFlagsExitTwoNamingTheFlag) {
  FakeRig rig(RigSettings());
  const std::string out = " --out " + (dir_ / "d.csv").string();
  Outcome r = Run("drive --policy " + policy_ + " --target 162 72 307" + out +
                  " --transport.dds inprocess");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--run.id"), std::string::npos) << r.err;
  r = Run("drive --policy " + policy_ + " --target 162 72 307 --trajectory circle" + out + Net());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("give exactly one of"), std::string::npos) << r.err;
  r = Run("drive --policy " + policy_ + " --target 162 72 307 --start 160 160 160 160 160 250" +
          out + Net());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--start: length 6"), std::string::npos) << r.err;
  r = Run("rig jog --command 150 150 150 150 150 150 --transport.dds inprocess");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--run.id"), std::string::npos) << r.err;
  r = Run("rig jog --command 150 150 150" + Net());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--command takes 6 values"), std::string::npos) << r.err;
  r = Run("rig jog --command 150 150 nan 150 150 150" + Net());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--command"), std::string::npos) << r.err;
  r = Run("rig estop" + std::string(" --transport.dds inprocess"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--run.id"), std::string::npos) << r.err;
  EXPECT_EQ(rig.steps(), 0u) << "nothing may reach the rig";
}

TEST_F(DriveRigTest, JogEStopReleaseAndStatusAsAnOperatorUsesThem) {
  FakeRig rig(RigSettings());
  Outcome r = Run("rig jog --command 150 151 152 153 154 155" + Net());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("applied_mm=150,151,152,153,154,155"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("result=ok"), std::string::npos);
  r = Run("rig estop --reason test" + Net());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("status=ESTOPPED"), std::string::npos) << r.out;
  r = Run("rig jog --command 150 150 150 150 150 150 --timeout 0.3" + Net());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("result=failed"), std::string::npos);
  EXPECT_NE(r.err.find("ESTOPPED"), std::string::npos) << r.err;
  r = Run("rig release" + Net());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("status=HOLDING"), std::string::npos) << r.out;
  r = Run("rig jog --command 150 150 150 150 150 150" + Net());
  EXPECT_EQ(r.code, 0) << r.err;
  r = Run("rig status --timeout 0.2" + Net());
  // The fake rig is lock-step: silent while idle, so status has nothing new to show.
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.err.find("silent while idle"), std::string::npos) << r.err;
  EXPECT_EQ(rig.estops(), 1u);
  EXPECT_EQ(rig.steps(), 4u) << "two jogs, each with its last command";
}

TEST_F(DriveRigTest, JogWhileAnotherClientDrivesIsBusy) {
  FakeRigSettings s = RigSettings();
  s.realtime = true;  // its states show whom it serves
  FakeRig rig(s);
  transport::TransportSettings t = RigSettings().transport;
  auto participant = transport::CreateParticipant(t);
  services::RigClient other(*participant, "other");
  ASSERT_TRUE(other.WaitForRig(std::chrono::milliseconds(2000)).ok());
  const std::vector<double> c(6, 160.0);
  ASSERT_TRUE(other.Step(c, std::chrono::milliseconds(2000)).ok());
  const Outcome r = Run("rig jog --command 150 150 150 150 150 150 --timeout 0.3" + Net());
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.out.find("result=busy"), std::string::npos) << r.out;
  EXPECT_GE(rig.refused(), 1u);
}

TEST_F(DriveRigTest, ARealtimeRigPacesTheLoopAndDriveReportsItsJitter) {
  FakeRigSettings s = RigSettings();
  s.realtime = true;
  FakeRig rig(s);
  const fs::path out = dir_ / "drive.csv";
  const Outcome r = Run("drive --policy " + policy_ + " --target 162 72 307 --steps 20 --out " +
                        out.string() + Net());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("at the 10.0 ms control step: interval_ms p50="), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("jitter_ms p50="), std::string::npos) << r.out;
  EXPECT_EQ(Csv(out).size(), 20u);
}

TEST_F(DriveRigTest, CalibrateThroughTheRigFitsTheRigsArm) {
  FakeRigSettings s = RigSettings();
  s.arm.connector_mm = 23.0;  // the rig's arm is not the nominal one
  FakeRig rig(s);
  const fs::path conf = dir_ / "arm.conf";
  const Outcome r = Run("calibrate --rig --plan 16 --hold-steps 3 --average-steps 1 --out " +
                        conf.string() + Net());
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_TRUE(fs::exists(dir_ / "arm.rig_static.csv"));
  EXPECT_NE(r.out.find("fit: 16 measurements"), std::string::npos) << r.out;
  const std::string fitted = ReadAll(conf);
  EXPECT_NE(fitted.find("arm.connector_mm = 23"), std::string::npos) << fitted;
  EXPECT_FALSE(rig.client_active());
}

TEST_F(DriveRigTest, CalibrateThroughTheRigRefusesBadCombinations) {
  const fs::path conf = dir_ / "arm.conf";
  Outcome r =
      Run("calibrate --rig --plan 16 --out " + conf.string() + " --transport.dds inprocess");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--run.id"), std::string::npos) << r.err;
  r = Run("calibrate --rig --out " + conf.string() + Net());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--plan"), std::string::npos) << r.err;
  r = Run("calibrate --rig --plan 16 --out " + conf.string() + " --timeout 0.2" + Net());
  EXPECT_EQ(r.code, 1) << "no rig";
  EXPECT_NE(r.err.find("no rig answered"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(conf));
}

}  // namespace
}  // namespace softarm
