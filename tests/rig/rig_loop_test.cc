// RigLoop's semantics without DDS or real time: one client, refusals counted, the
// watchdog, the e-stop latch, `last`, stale measurements and driver faults.
#include "libs/rig/rig_loop.h"

#include <gtest/gtest.h>

#include "tests/rig/rig_test_support.h"

namespace softarm::rig {
namespace {

using namespace std::chrono_literals;
using Clock = RigLoop::Clock;
using testing::ClientIdentity;
using testing::Command;
using testing::Control;

const proto::ProcessIdentity kA = ClientIdentity("drive", "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa");
const proto::ProcessIdentity kB = ClientIdentity("jog", "bbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbb");

util::Result<DriverReply> Meas(std::uint64_t seq) {
  return DriverReply(Measurement{seq, {1, 2, 3}, std::nullopt});
}

class RigLoopTest : public ::testing::Test {
 protected:
  RigLoopTest() : loop_(Make(settings_)) {}

  RigLoop Make(const RigSettings& s) {
    auto e = ResolveEnvelope(s, arm::ArmParams());
    EXPECT_TRUE(e.ok());
    proto::ProcessIdentity rig = ClientIdentity("rig", "cccccccccccccccccccccccccccccccc");
    return RigLoop(s, *e, rig);
  }
  // One step with a good measurement.
  proto::RigState Step(Clock::time_point now) {
    const StepPlan p = loop_.Plan(now);
    return loop_.Finish(p, Meas(p.seq), 1, 0.001);
  }

  RigSettings settings_;
  RigLoop loop_;
  const Clock::time_point t0_ = Clock::now();
};

TEST_F(RigLoopTest, WithoutAClientTheRigHoldsTheInitialCommand) {
  const proto::RigState s = Step(t0_);
  EXPECT_EQ(s.status(), proto::RigState::HOLDING);
  EXPECT_EQ(s.step(), 0u);
  ASSERT_EQ(s.applied_mm_size(), 6);
  EXPECT_EQ(s.applied_mm(0), 160.0);
  EXPECT_EQ(s.tip_mm_size(), 3);
  EXPECT_EQ(s.control_step_s(), kControlStepSeconds);
}

TEST_F(RigLoopTest, FirstClientTakesTheRigAndASecondIsRefusedAndCounted) {
  EXPECT_TRUE(loop_.OfferCommand(Command(kA, 0, {161, 160, 160, 160, 160, 160}), t0_));
  EXPECT_FALSE(loop_.OfferCommand(Command(kB, 0, {190, 190, 190, 190, 190, 190}), t0_));
  const proto::RigState s = Step(t0_ + 1ms);
  EXPECT_EQ(s.status(), proto::RigState::ACTIVE);
  EXPECT_EQ(s.client_incarnation(), kA.incarnation());
  EXPECT_EQ(s.client_seq(), 0u);
  EXPECT_EQ(s.applied_mm(0), 161.0) << "the second client's command never applied";
  EXPECT_EQ(s.counters().refused_commands(), 1u);
  EXPECT_FALSE(loop_.OfferCommand(Command(kB, 1, {190, 190, 190, 190, 190, 190}), t0_ + 2ms));
  EXPECT_EQ(Step(t0_ + 3ms).counters().refused_commands(), 2u);
}

TEST_F(RigLoopTest, LockStepMakesNoExtraStepForARefusedCommandWhileAClientIsActive) {
  ASSERT_TRUE(loop_.OfferCommand(Command(kA, 0, {161, 160, 160, 160, 160, 160}), t0_));
  Step(t0_);
  EXPECT_FALSE(loop_.LockStepDue(t0_ + 1ms));
  EXPECT_FALSE(loop_.OfferCommand(Command(kB, 0, {190, 190, 190, 190, 190, 190}), t0_ + 1ms));
  EXPECT_FALSE(loop_.LockStepDue(t0_ + 1ms)) << "a lock-step plan keeps one step per command";
  loop_.EStop("test");
  EXPECT_TRUE(loop_.LockStepDue(t0_ + 2ms));
  Step(t0_ + 2ms);
  EXPECT_FALSE(loop_.OfferCommand(Command(kA, 1, {161, 160, 160, 160, 160, 160}), t0_ + 3ms));
  EXPECT_TRUE(loop_.LockStepDue(t0_ + 3ms)) << "the refused client gets an ESTOPPED state";
}

TEST_F(RigLoopTest, RepeatedOrOldClientSeqIsRefused) {
  EXPECT_TRUE(loop_.OfferCommand(Command(kA, 5, {161, 160, 160, 160, 160, 160}), t0_));
  Step(t0_);
  EXPECT_FALSE(loop_.OfferCommand(Command(kA, 5, {170, 160, 160, 160, 160, 160}), t0_ + 1ms));
  EXPECT_FALSE(loop_.OfferCommand(Command(kA, 4, {170, 160, 160, 160, 160, 160}), t0_ + 1ms));
  EXPECT_TRUE(loop_.OfferCommand(Command(kA, 6, {162, 160, 160, 160, 160, 160}), t0_ + 1ms));
  const proto::RigState s = Step(t0_ + 2ms);
  EXPECT_EQ(s.applied_mm(0), 162.0);
  EXPECT_EQ(s.counters().refused_commands(), 2u);
}

TEST_F(RigLoopTest, OutOfBoundsAndTooFastCommandsAreClampedAndRateLimitedAndCounted) {
  ASSERT_TRUE(loop_.OfferCommand(Command(kA, 0, {500, 160, 160, 160, 160, 160}), t0_));
  const proto::RigState s = Step(t0_);
  EXPECT_EQ(s.applied_mm(0), 165.0) << "clamped to 200, then at most 5 mm from 160";
  EXPECT_EQ(s.counters().clamped(), 1u);
  EXPECT_EQ(s.counters().rate_limited(), 1u);
  ASSERT_TRUE(loop_.OfferCommand(Command(kA, 1, {166, 160, 160, 160, 160, 160}), t0_ + 1ms));
  const proto::RigState t = Step(t0_ + 1ms);
  EXPECT_EQ(t.applied_mm(0), 166.0);
  EXPECT_EQ(t.counters().clamped(), 1u);
  EXPECT_EQ(t.counters().rate_limited(), 1u);
}

TEST_F(RigLoopTest, WatchdogTripsToHoldingAtTheLastAppliedCommandAndFreesTheRig) {
  ASSERT_TRUE(loop_.OfferCommand(Command(kA, 0, {163, 160, 160, 160, 160, 160}), t0_));
  EXPECT_EQ(Step(t0_).status(), proto::RigState::ACTIVE);
  EXPECT_EQ(Step(t0_ + 99ms).status(), proto::RigState::ACTIVE) << "client still within 100 ms";
  const proto::RigState s = Step(t0_ + 101ms);
  EXPECT_EQ(s.status(), proto::RigState::HOLDING);
  EXPECT_NE(s.status_text().find("watchdog"), std::string::npos) << s.status_text();
  EXPECT_EQ(s.applied_mm(0), 163.0) << "safe_mode hold keeps the last applied command";
  EXPECT_EQ(s.counters().watchdog_trips(), 1u);
  EXPECT_EQ(Step(t0_ + 200ms).counters().watchdog_trips(), 1u) << "counted once";
  EXPECT_TRUE(loop_.OfferCommand(Command(kB, 0, {161, 160, 160, 160, 160, 160}), t0_ + 201ms))
      << "another client may take the rig after the trip";
}

TEST_F(RigLoopTest, WatchdogWithSafeModeCommandGoesToTheSafeCommand) {
  settings_.safe_mode = "command";
  settings_.safe_command_mm = {150};
  settings_.max_step_mm = 0;
  RigLoop loop = Make(settings_);
  ASSERT_TRUE(loop.OfferCommand(Command(kA, 0, {170, 170, 170, 170, 170, 170}), t0_));
  const StepPlan a = loop.Plan(t0_);
  EXPECT_EQ(a.applied[0], 170.0);
  loop.Finish(a, Meas(a.seq), 0, 0);
  const StepPlan h = loop.Plan(t0_ + 150ms);
  EXPECT_EQ(h.status, proto::RigState::HOLDING);
  EXPECT_EQ(h.applied, (Commands{150, 150, 150, 150, 150, 150}));
}

TEST_F(RigLoopTest, LastReleasesTheClientAtOnce) {
  ASSERT_TRUE(loop_.OfferCommand(Command(kA, 0, {161, 160, 160, 160, 160, 160}, true), t0_));
  EXPECT_EQ(Step(t0_).status(), proto::RigState::ACTIVE);
  EXPECT_TRUE(loop_.LockStepDue(t0_)) << "lock-step shows the HOLDING step at once";
  const proto::RigState s = Step(t0_ + 1ms);
  EXPECT_EQ(s.status(), proto::RigState::HOLDING);
  EXPECT_EQ(s.counters().watchdog_trips(), 0u);
  EXPECT_TRUE(loop_.OfferCommand(Command(kB, 0, {161, 160, 160, 160, 160, 160}), t0_ + 2ms));
}

TEST_F(RigLoopTest, EStopIsLatchedUntilReleaseAndRefusesCommands) {
  ASSERT_TRUE(loop_.OfferCommand(Command(kA, 0, {164, 160, 160, 160, 160, 160}), t0_));
  Step(t0_);
  loop_.OfferControl(Control(kB, proto::RigControl::ESTOP, 1));
  const proto::RigState s = Step(t0_ + 1ms);
  EXPECT_EQ(s.status(), proto::RigState::ESTOPPED) << "from the next control step";
  EXPECT_EQ(s.applied_mm(0), 164.0);
  EXPECT_EQ(s.counters().estops(), 1u);
  EXPECT_EQ(s.control_seq(), 1u);
  EXPECT_FALSE(loop_.OfferCommand(Command(kA, 1, {170, 160, 160, 160, 160, 160}), t0_ + 2ms));
  EXPECT_FALSE(loop_.OfferCommand(Command(kB, 0, {170, 160, 160, 160, 160, 160}), t0_ + 2ms));
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(Step(t0_ + std::chrono::milliseconds(3 + 100 * i)).status(),
              proto::RigState::ESTOPPED)
        << "latched, whatever the time";
  }
  loop_.OfferControl(Control(kB, proto::RigControl::ESTOP, 2));
  EXPECT_EQ(Step(t0_ + 3s).counters().estops(), 1u) << "a second ESTOP while latched is not new";
  loop_.OfferControl(Control(kB, proto::RigControl::RELEASE, 3));
  const proto::RigState r = Step(t0_ + 4s);
  EXPECT_EQ(r.status(), proto::RigState::HOLDING) << "released, no client until one commands";
  EXPECT_EQ(r.control_seq(), 3u);
  EXPECT_EQ(r.counters().refused_commands(), 2u);
  EXPECT_TRUE(loop_.OfferCommand(Command(kA, 2, {165, 160, 160, 160, 160, 160}), t0_ + 4s));
  EXPECT_EQ(Step(t0_ + 4s).status(), proto::RigState::ACTIVE);
}

TEST_F(RigLoopTest, StaleMeasurementIsCountedWithAnEmptyTipAndEnoughOfThemFault) {
  settings_.max_stale_steps = 3;
  RigLoop loop = Make(settings_);
  for (int i = 0; i < 2; ++i) {
    const StepPlan p = loop.Plan(t0_);
    const proto::RigState s = loop.Finish(p, util::Unavailable("late"), 0, 0.008);
    EXPECT_EQ(s.status(), proto::RigState::HOLDING);
    EXPECT_EQ(s.tip_mm_size(), 0);
    EXPECT_EQ(s.counters().stale_measurements(), static_cast<std::uint64_t>(i + 1));
  }
  const StepPlan good = loop.Plan(t0_);
  EXPECT_EQ(loop.Finish(good, Meas(good.seq), 0, 0).tip_mm_size(), 3) << "the run is broken";
  for (int i = 0; i < 3; ++i) {
    const StepPlan p = loop.Plan(t0_);
    const proto::RigState s = loop.Finish(p, util::Unavailable("late"), 0, 0.008);
    EXPECT_EQ(s.status(), i < 2 ? proto::RigState::HOLDING : proto::RigState::FAULT);
  }
  EXPECT_TRUE(loop.faulted());
  EXPECT_NE(loop.fault_reason().find("stalled"), std::string::npos);
  EXPECT_EQ(loop.counters().driver_faults(), 1u);
  EXPECT_FALSE(loop.Plan(t0_).send) << "nothing more goes to a faulted driver";
}

TEST_F(RigLoopTest, DriverFaultLineExitAndGarbageEachFaultWithTheReason) {
  const util::Result<DriverReply> outcomes[] = {
      DriverReply(DriverFault{0, "valve stuck"}),
      util::IoError("driver exited with status 3"),
      util::BadInput("driver wrote garbage: not a driver line"),
  };
  const char* reasons[] = {"valve stuck", "status 3", "garbage"};
  for (int i = 0; i < 3; ++i) {
    RigLoop loop = Make(settings_);
    ASSERT_TRUE(loop.OfferCommand(Command(kA, 0, {161, 160, 160, 160, 160, 160}), t0_));
    const StepPlan p = loop.Plan(t0_);
    const proto::RigState s = loop.Finish(p, outcomes[i], 0, 0);
    EXPECT_EQ(s.status(), proto::RigState::FAULT);
    EXPECT_NE(s.status_text().find(reasons[i]), std::string::npos) << s.status_text();
    EXPECT_EQ(s.counters().driver_faults(), 1u);
    EXPECT_FALSE(loop.OfferCommand(Command(kA, 1, {161, 160, 160, 160, 160, 160}), t0_));
  }
}

}  // namespace
}  // namespace softarm::rig
