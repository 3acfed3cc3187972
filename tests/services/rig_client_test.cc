// RigClient against a fake rig on the in-process transport (tests/services/fake_rig.h):
// lock-step answers, a second client refused, a rig that faults, goes silent or is
// e-stopped, and the e-stop / release acknowledgments.
#include "services/common/rig_client.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "tests/services/fake_rig.h"

namespace softarm::services {
namespace {

using std::chrono::milliseconds;
using testing::FakeRig;
using testing::FakeRigSettings;

transport::TransportSettings InProcess() {
  transport::TransportSettings t;
  t.backend = transport::Backend::kInProcess;
  std::string run = "rig";
  run += std::to_string(::getpid());
  run += '_';
  for (char c : std::string(::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    run += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  }
  t.run_id = run.substr(0, 60);
  return t;
}

FakeRigSettings Rig(const transport::TransportSettings& t) {
  FakeRigSettings s;
  s.transport = t;
  return s;
}

const std::vector<double> kStraight(6, 160.0);

TEST(RigClientTest, StepReturnsTheRigsAnswerToThatCommand) {
  const auto t = InProcess();
  FakeRig rig(Rig(t));
  auto participant = transport::CreateParticipant(t);
  RigClient client(*participant, "test");
  ASSERT_TRUE(client.WaitForRig(milliseconds(2000)).ok());
  for (int i = 0; i < 5; ++i) {
    std::vector<double> c(6, 150.0 + i);
    auto state = client.Step(c, milliseconds(2000));
    ASSERT_TRUE(state.ok()) << state.error().message();
    EXPECT_EQ(state->client_incarnation(), client.identity().incarnation());
    EXPECT_EQ(state->client_seq(), static_cast<std::uint64_t>(i));
    EXPECT_EQ(state->status(), proto::RigState::ACTIVE);
    ASSERT_EQ(state->applied_mm_size(), 6);
    EXPECT_DOUBLE_EQ(state->applied_mm(0), 150.0 + i);
    EXPECT_EQ(state->tip_mm_size(), 3);
  }
  EXPECT_EQ(client.next_seq(), 5u);
  EXPECT_TRUE(client.Finish().ok());
  for (int i = 0; i < 200 && rig.client_active(); ++i) std::this_thread::sleep_for(milliseconds(5));
  EXPECT_FALSE(rig.client_active()) << "last=true must release the client";
}

TEST(RigClientTest, TheRigClampsAndTheClientReportsWhatWasApplied) {
  const auto t = InProcess();
  FakeRig rig(Rig(t));
  auto participant = transport::CreateParticipant(t);
  RigClient client(*participant, "test");
  ASSERT_TRUE(client.WaitForRig(milliseconds(2000)).ok());
  const std::vector<double> far(6, 1000.0);
  auto state = client.Step(far, milliseconds(2000));
  ASSERT_TRUE(state.ok()) << state.error().message();
  EXPECT_DOUBLE_EQ(state->applied_mm(0), 200.0);
}

TEST(RigClientTest, ASecondClientIsRefusedWhileTheFirstIsActive) {
  const auto t = InProcess();
  FakeRig rig(Rig(t));
  auto participant = transport::CreateParticipant(t);
  RigClient first(*participant, "first");
  RigClient second(*participant, "second");
  ASSERT_TRUE(first.WaitForRig(milliseconds(2000)).ok());
  ASSERT_TRUE(first.Step(kStraight, milliseconds(2000)).ok());
  auto refused = second.Step(kStraight, milliseconds(300));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code(), util::ErrorCode::kBusy) << refused.error().message();
  EXPECT_NE(refused.error().message().find("another client"), std::string::npos);
  EXPECT_EQ(rig.refused(), 1u);
  // The first one goes on undisturbed, and once it is done the second may take the rig.
  ASSERT_TRUE(first.Step(kStraight, milliseconds(2000)).ok());
  ASSERT_TRUE(first.Finish().ok());
  for (int i = 0; i < 200 && rig.client_active(); ++i) std::this_thread::sleep_for(milliseconds(5));
  auto now = second.Step(kStraight, milliseconds(2000));
  EXPECT_TRUE(now.ok()) << now.error().message();
}

TEST(RigClientTest, AFaultIsAnErrorNamingTheRigsStatusText) {
  const auto t = InProcess();
  FakeRigSettings s = Rig(t);
  s.fault_after = 2;
  FakeRig rig(s);
  auto participant = transport::CreateParticipant(t);
  RigClient client(*participant, "test");
  ASSERT_TRUE(client.WaitForRig(milliseconds(2000)).ok());
  ASSERT_TRUE(client.Step(kStraight, milliseconds(2000)).ok());
  ASSERT_TRUE(client.Step(kStraight, milliseconds(2000)).ok());
  auto fault = client.Step(kStraight, milliseconds(2000));
  ASSERT_FALSE(fault.ok());
  EXPECT_EQ(fault.error().code(), util::ErrorCode::kUnavailable);
  EXPECT_NE(fault.error().message().find("FAULT"), std::string::npos) << fault.error().message();
  EXPECT_NE(fault.error().message().find("driver exited with status 1"), std::string::npos)
      << fault.error().message();
}

TEST(RigClientTest, AWatchdogReleaseIsAnErrorAtOnceNotATimeout) {
  const auto t = InProcess();
  FakeRigSettings s = Rig(t);
  s.watchdog_after = 2;
  FakeRig rig(s);
  auto participant = transport::CreateParticipant(t);
  RigClient client(*participant, "test");
  ASSERT_TRUE(client.WaitForRig(milliseconds(2000)).ok());
  ASSERT_TRUE(client.Step(kStraight, milliseconds(2000)).ok());
  ASSERT_TRUE(client.Step(kStraight, milliseconds(2000)).ok());
  const auto t0 = std::chrono::steady_clock::now();
  auto released = client.Step(kStraight, milliseconds(5000));
  ASSERT_FALSE(released.ok());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, milliseconds(4000)) << "not a timeout";
  EXPECT_EQ(released.error().code(), util::ErrorCode::kUnavailable);
  EXPECT_NE(released.error().message().find("let this client go"), std::string::npos)
      << released.error().message();
  EXPECT_NE(released.error().message().find("watchdog"), std::string::npos);
  ASSERT_TRUE(client.stopped_by().has_value());
  EXPECT_EQ(client.stopped_by()->status(), proto::RigState::HOLDING);
  // The next command takes the rig again.
  EXPECT_TRUE(client.Step(kStraight, milliseconds(2000)).ok());
}

TEST(RigClientTest, AWatchdogReleaseBetweenTwoStepsFailsTheNextOne) {
  const auto t = InProcess();
  FakeRig rig(Rig(t));
  auto participant = transport::CreateParticipant(t);
  RigClient client(*participant, "test");
  ASSERT_TRUE(client.WaitForRig(milliseconds(2000)).ok());
  ASSERT_TRUE(client.Step(kStraight, milliseconds(2000)).ok());
  // Another client's release is none of this one's business.
  rig.Announce(proto::RigState::HOLDING, "watchdog: no command from x-1 (0badf00d) for 120 ms");
  ASSERT_TRUE(client.Step(kStraight, milliseconds(2000)).ok());
  rig.Announce(proto::RigState::HOLDING, "watchdog: no command from test (" +
                                             client.identity().incarnation().substr(0, 8) +
                                             ") for 120 ms");
  auto released = client.Step(kStraight, milliseconds(2000));
  ASSERT_FALSE(released.ok());
  EXPECT_NE(released.error().message().find("let this client go"), std::string::npos)
      << released.error().message();
  EXPECT_EQ(rig.steps(), 2u) << "the command after the release was not sent";
  // After Finish() the rig's "done" is expected, and a new session may step again.
  ASSERT_TRUE(client.Step(kStraight, milliseconds(2000)).ok());
  ASSERT_TRUE(client.Finish().ok());
  rig.Announce(proto::RigState::HOLDING,
               "client test (" + client.identity().incarnation().substr(0, 8) + ") done");
  EXPECT_TRUE(client.Step(kStraight, milliseconds(2000)).ok());
}

TEST(RigClientTest, ASilentRigTimesOutWithTheSeqAndTheLastStatus) {
  const auto t = InProcess();
  FakeRigSettings s = Rig(t);
  s.silent_after = 1;
  FakeRig rig(s);
  auto participant = transport::CreateParticipant(t);
  RigClient client(*participant, "test");
  ASSERT_TRUE(client.WaitForRig(milliseconds(2000)).ok());
  ASSERT_TRUE(client.Step(kStraight, milliseconds(2000)).ok());
  auto silent = client.Step(kStraight, milliseconds(200));
  ASSERT_FALSE(silent.ok());
  EXPECT_EQ(silent.error().code(), util::ErrorCode::kUnavailable);
  EXPECT_NE(silent.error().message().find("did not answer client_seq 1 within 200 ms"),
            std::string::npos)
      << silent.error().message();
  EXPECT_NE(silent.error().message().find("ACTIVE"), std::string::npos) << silent.error().message();
}

TEST(RigClientTest, NoRigIsUnavailable) {
  const auto t = InProcess();
  auto participant = transport::CreateParticipant(t);
  RigClient client(*participant, "test");
  const util::Status none = client.WaitForRig(milliseconds(100));
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code(), util::ErrorCode::kUnavailable);
  auto step = client.Step(kStraight, milliseconds(100));
  ASSERT_FALSE(step.ok());
  EXPECT_NE(step.error().message().find("no state heard"), std::string::npos);
}

TEST(RigClientTest, CommandsThatAreNotSixFiniteValuesAreRefusedBeforeSending) {
  const auto t = InProcess();
  FakeRig rig(Rig(t));
  auto participant = transport::CreateParticipant(t);
  RigClient client(*participant, "test");
  const std::vector<double> five(5, 160.0);
  auto a = client.Step(five, milliseconds(100));
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.error().code(), util::ErrorCode::kBadInput);
  std::vector<double> nan = kStraight;
  nan[3] = std::numeric_limits<double>::quiet_NaN();
  auto b = client.Step(nan, milliseconds(100));
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.error().code(), util::ErrorCode::kBadInput);
  EXPECT_NE(b.error().message().find("c4"), std::string::npos) << b.error().message();
  EXPECT_EQ(client.next_seq(), 0u) << "nothing may have been sent";
  EXPECT_EQ(rig.steps(), 0u);
}

TEST(RigClientTest, EStopIsAcknowledgedAndStopsTheNextStepUntilReleased) {
  const auto t = InProcess();
  FakeRig rig(Rig(t));
  auto participant = transport::CreateParticipant(t);
  RigClient driver(*participant, "drive");
  RigClient operator_client(*participant, "operator");
  ASSERT_TRUE(driver.WaitForRig(milliseconds(2000)).ok());
  ASSERT_TRUE(driver.Step(kStraight, milliseconds(2000)).ok());
  auto stopped = operator_client.EStop("test", milliseconds(2000));
  ASSERT_TRUE(stopped.ok()) << stopped.error().message();
  EXPECT_EQ(stopped->status(), proto::RigState::ESTOPPED);
  EXPECT_EQ(stopped->control_seq(), 1u);
  EXPECT_EQ(rig.estops(), 1u);
  // The e-stopped rig ignores commands: the driver's next step fails, naming why.
  auto refused = driver.Step(kStraight, milliseconds(200));
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message().find("ESTOPPED"), std::string::npos)
      << refused.error().message();
  auto released = operator_client.Release("test", milliseconds(2000));
  ASSERT_TRUE(released.ok()) << released.error().message();
  EXPECT_EQ(released->control_seq(), 2u);
  EXPECT_NE(released->status(), proto::RigState::ESTOPPED);
  EXPECT_TRUE(driver.Step(kStraight, milliseconds(2000)).ok());
}

TEST(RigClientTest, EStopWithoutARigTimesOut) {
  const auto t = InProcess();
  auto participant = transport::CreateParticipant(t);
  RigClient client(*participant, "operator");
  auto r = client.EStop("test", milliseconds(100));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), util::ErrorCode::kUnavailable);
  EXPECT_NE(r.error().message().find("e-stop"), std::string::npos);
}

TEST(RigClientTest, SendStreamsAndLatestIsTheNewestState) {
  const auto t = InProcess();
  FakeRig rig(Rig(t));
  auto participant = transport::CreateParticipant(t);
  RigClient client(*participant, "test");
  ASSERT_TRUE(client.WaitForRig(milliseconds(2000)).ok());
  for (int i = 0; i < 3; ++i) {
    auto seq = client.Send(std::vector<double>(6, 151.0 + i));
    ASSERT_TRUE(seq.ok());
    EXPECT_EQ(*seq, static_cast<std::uint64_t>(i));
  }
  std::optional<proto::RigState> latest;
  for (int i = 0; i < 400; ++i) {
    latest = client.Latest();
    if (latest && latest->client_seq() == 2) break;
    std::this_thread::sleep_for(milliseconds(5));
  }
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->client_seq(), 2u);
  EXPECT_DOUBLE_EQ(latest->applied_mm(0), 153.0);
}

}  // namespace
}  // namespace softarm::services
