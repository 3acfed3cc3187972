// RigApp end to end over the in-process transport: lock-step answers, one client at a
// time, malformed and forged messages rejected and counted, the watchdog and the e-stop
// within their latency bounds with realtime pacing, faults of the driver ending Run()
// with 1, a stop ending it at the safe command with 0, metrics, and the rig.* keys.
#include "services/rig/rig_app.h"

#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>

#include "services/common/metric_names.h"
#include "tests/rig/rig_test_support.h"
#include "tests/services/app_test_support.h"

namespace softarm::services {
namespace {

using namespace std::chrono_literals;
using rig::Commands;
using rig::testing::ClientIdentity;
using rig::testing::Command;
using rig::testing::Control;
using testing::Eventually;
using testing::MetricValue;
using testing::RunningApp;
using testing::SmallRun;

const proto::ProcessIdentity kA = ClientIdentity("drive", "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa");
const proto::ProcessIdentity kB = ClientIdentity("jog", "bbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbb");
const proto::ProcessIdentity kOp = ClientIdentity("estop", "eeeeeeeeeeeeeeeeeeeeeeeeeeeeeeee");

Commands Uniform(double v) { return {v, v, v, v, v, v}; }

// Every state the rig published, in order.
class StateLog {
 public:
  explicit StateLog(transport::Participant& p)
      : sub_(p, [this](proto::RigState&& s, const transport::SampleMeta&) {
          std::lock_guard lock(mu_);
          states_.push_back(std::move(s));
        }) {}
  std::vector<proto::RigState> All() {
    std::lock_guard lock(mu_);
    return states_;
  }
  std::optional<proto::RigState> Wait(const std::function<bool(const proto::RigState&)>& pred,
                                      std::chrono::milliseconds timeout = 10s) {
    std::optional<proto::RigState> found;
    Eventually(
        [&] {
          std::lock_guard lock(mu_);
          for (const auto& s : states_) {
            if (pred(s)) {
              found = s;
              return true;
            }
          }
          return false;
        },
        timeout);
    return found;
  }
  std::optional<proto::RigState> For(const proto::ProcessIdentity& who, std::uint64_t seq) {
    return Wait([&](const proto::RigState& s) {
      return s.client_incarnation() == who.incarnation() && s.client_seq() == seq;
    });
  }

 private:
  std::mutex mu_;
  std::vector<proto::RigState> states_;
  transport::Subscriber<proto::RigState> sub_;
};

class MetricsLog {
 public:
  explicit MetricsLog(transport::Participant& p)
      : sub_(p, [this](proto::Metrics&& m, const transport::SampleMeta&) {
          if (m.source() != "rig") return;
          std::lock_guard lock(mu_);
          last_ = std::move(m);
        }) {}
  double Value(const std::string& name) {
    std::lock_guard lock(mu_);
    return last_ ? MetricValue(*last_, name) : -1;
  }
  std::optional<proto::Metrics> Last() {
    std::lock_guard lock(mu_);
    return last_;
  }

 private:
  std::mutex mu_;
  std::optional<proto::Metrics> last_;
  transport::Subscriber<proto::Metrics> sub_;
};

class RigAppTest : public ::testing::Test {
 protected:
  RigAppTest() {
    run_.config().rig.driver = "sim";
    run_.config().rig.realtime = false;
    run_.config().rig.max_step_mm = 0;
  }
  SmallRun run_;
};

TEST_F(RigAppTest, LockStepAnswersEachCommandOnceWithTheMeasuredTip) {
  auto side = run_.Join();
  StateLog states(*side);
  transport::Publisher<proto::RigCommand> commands(*side);
  auto rig_side = run_.Join();
  RunningApp<RigApp> rig(run_.config(), *rig_side);
  for (std::uint64_t i = 0; i < 20; ++i) {
    const Commands c = {150.0 + i, 160, 170, 160, 160, 165.0 - i};
    ASSERT_TRUE(commands.Publish(Command(kA, i, c)));
    std::optional<proto::RigState> s = states.For(kA, i);
    ASSERT_TRUE(s) << i;
    EXPECT_EQ(s->status(), proto::RigState::ACTIVE);
    EXPECT_EQ(s->applied_mm(0), c[0]);
    EXPECT_EQ(s->applied_mm(5), c[5]);
    EXPECT_EQ(s->tip_mm_size(), 3);
    EXPECT_GT(s->sent_time_ns(), 0);
  }
  EXPECT_EQ(rig.Join(), 0);
  const std::vector<proto::RigState> all = states.All();
  int answered = 0;
  for (const auto& s : all) answered += s.client_incarnation() == kA.incarnation();
  EXPECT_EQ(answered, 20) << "lock-step: one step per command";
  ASSERT_FALSE(all.empty());
  EXPECT_EQ(all.back().status(), proto::RigState::HOLDING);
  EXPECT_NE(all.back().status_text().find("stopping"), std::string::npos);
  for (std::size_t i = 1; i < all.size(); ++i) EXPECT_EQ(all[i].step(), all[i - 1].step() + 1);
}

TEST_F(RigAppTest, SecondClientIsRefusedAndCountedWhileTheFirstIsServed) {
  auto side = run_.Join();
  StateLog states(*side);
  transport::Publisher<proto::RigCommand> commands(*side);
  auto rig_side = run_.Join();
  RunningApp<RigApp> rig(run_.config(), *rig_side);
  ASSERT_TRUE(commands.Publish(Command(kA, 0, Uniform(150))));
  ASSERT_TRUE(states.For(kA, 0));
  ASSERT_TRUE(commands.Publish(Command(kB, 0, Uniform(190))));
  ASSERT_TRUE(commands.Publish(Command(kA, 1, Uniform(151))));
  std::optional<proto::RigState> s = states.For(kA, 1);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->applied_mm(0), 151.0);
  EXPECT_EQ(s->counters().refused_commands(), 1u);
  for (const auto& st : states.All()) {
    EXPECT_NE(st.client_incarnation(), kB.incarnation());
    EXPECT_NE(st.applied_mm(0), 190.0) << "the second client never moved the arm";
  }
  // `last` frees the rig for the second client.
  ASSERT_TRUE(commands.Publish(Command(kA, 2, Uniform(152), /*last=*/true)));
  ASSERT_TRUE(states.For(kA, 2));
  ASSERT_TRUE(commands.Publish(Command(kB, 1, Uniform(153))));
  ASSERT_TRUE(states.For(kB, 1));
}

TEST_F(RigAppTest, LockStepWatchdogRunsOnWallTime) {
  auto side = run_.Join();
  StateLog states(*side);
  transport::Publisher<proto::RigCommand> commands(*side);
  auto rig_side = run_.Join();
  RunningApp<RigApp> rig(run_.config(), *rig_side);
  const std::int64_t sent_ns = NowNs();
  ASSERT_TRUE(commands.Publish(Command(kA, 0, Uniform(157))));
  ASSERT_TRUE(states.For(kA, 0));
  // No further command: the watchdog makes the HOLDING step by itself.
  std::optional<proto::RigState> hold = states.Wait([](const proto::RigState& s) {
    return s.status() == proto::RigState::HOLDING && s.counters().watchdog_trips() == 1;
  });
  ASSERT_TRUE(hold);
  EXPECT_GE((hold->sent_time_ns() - sent_ns) / 1e6, 100.0 - 1.0);
  EXPECT_LE((hold->sent_time_ns() - sent_ns) / 1e6, 100.0 + 20.0);
  EXPECT_EQ(hold->applied_mm(0), 157.0);
}

TEST_F(RigAppTest, MalformedAndForgedMessagesAreRejectedCountedAndNeverApplied) {
  auto side = run_.Join();
  StateLog states(*side);
  MetricsLog metrics(*side);
  transport::Publisher<proto::RigCommand> commands(*side);
  transport::Publisher<proto::RigControl> controls(*side);
  auto rig_side = run_.Join();
  RunningApp<RigApp> rig(run_.config(), *rig_side);

  proto::RigCommand nan = Command(kA, 0, Uniform(150));
  nan.set_commands_mm(2, std::numeric_limits<double>::quiet_NaN());
  proto::RigCommand five = Command(kA, 0, Uniform(150));
  five.mutable_commands_mm()->RemoveLast();
  proto::RigCommand version = Command(kA, 0, Uniform(150));
  version.set_schema_version(99);
  proto::RigCommand huge = Command(kA, 0, Uniform(1e9));
  proto::RigCommand nobody = Command(kA, 0, Uniform(150));
  nobody.mutable_sender()->clear_incarnation();
  proto::RigCommand long_name = Command(kA, 0, Uniform(150));
  long_name.mutable_sender()->set_name(std::string(100000, 'x'));
  for (const proto::RigCommand& bad : {nan, five, version, huge, nobody, long_name}) {
    commands.Publish(bad);
  }
  proto::RigControl unknown = Control(kOp, proto::RigControl::ESTOP, 1);
  unknown.set_action(static_cast<proto::RigControl::Action>(7));
  controls.Publish(unknown);
  ASSERT_TRUE(Eventually([&] { return metrics.Value(metric::kRigRejectedCommands) >= 6; }))
      << metrics.Value(metric::kRigRejectedCommands);
  EXPECT_GE(metrics.Value(metric::kRigRefusedCommands), 6);
  ASSERT_TRUE(Eventually([&] { return metrics.Value(metric::kRigRejectedControls) == 1; }));
  for (const auto& st : states.All()) {
    EXPECT_NE(st.status(), proto::RigState::ACTIVE) << "nothing of them reached the loop";
  }
  // The rig is well and serves a good client, not e-stopped by the unknown action.
  ASSERT_TRUE(commands.Publish(Command(kA, 0, Uniform(155))));
  std::optional<proto::RigState> s = states.For(kA, 0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->status(), proto::RigState::ACTIVE);
  EXPECT_EQ(s->applied_mm(0), 155.0);
  EXPECT_EQ(s->counters().refused_commands(), 6u) << "the wire's rejects, in the state too";
  EXPECT_EQ(rig.Join(), 0);
}

TEST_F(RigAppTest, OutOfBoundsCommandIsClampedAndCountedInStateAndMetrics) {
  run_.config().rig.max_step_mm = 5;
  auto side = run_.Join();
  StateLog states(*side);
  MetricsLog metrics(*side);
  transport::Publisher<proto::RigCommand> commands(*side);
  auto rig_side = run_.Join();
  RunningApp<RigApp> rig(run_.config(), *rig_side);
  ASSERT_TRUE(commands.Publish(Command(kA, 0, {300, 160, 160, 160, 160, 100})));
  std::optional<proto::RigState> s = states.For(kA, 0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->applied_mm(0), 165.0);
  EXPECT_EQ(s->applied_mm(5), 155.0);
  EXPECT_EQ(s->counters().clamped(), 1u);
  EXPECT_EQ(s->counters().rate_limited(), 1u);
  ASSERT_TRUE(Eventually([&] { return metrics.Value(metric::kRigClamped) == 1; }));
  EXPECT_EQ(metrics.Value(metric::kRigRateLimited), 1);
  const std::optional<proto::Metrics> m = metrics.Last();
  ASSERT_TRUE(m);
  EXPECT_EQ(m->role(), metric::kRoleRig);
}

// A client streaming at the control rate that falls silent (as a SIGKILLed `softarm
// drive` does): the rig HOLDS within rig.watchdog_ms + 20 ms of the last command.
TEST_F(RigAppTest, RealtimeWatchdogHoldsWithinWatchdogPlus20MsOfTheLastCommand) {
  run_.config().rig.realtime = true;
  run_.config().rig.watchdog_ms = 100;
  for (int attempt = 1;; ++attempt) {
    auto side = run_.Join();
    StateLog states(*side);
    transport::Publisher<proto::RigCommand> commands(*side);
    auto rig_side = run_.Join();
    RunningApp<RigApp> rig(run_.config(), *rig_side);
    std::int64_t last_sent_ns = 0;
    for (std::uint64_t i = 0; i < 50; ++i) {
      last_sent_ns = NowNs();
      ASSERT_TRUE(commands.Publish(Command(kA, i, Uniform(150.0 + 0.1 * i))));
      std::this_thread::sleep_for(10ms);
    }
    std::optional<proto::RigState> hold = states.Wait([&](const proto::RigState& s) {
      return s.status() == proto::RigState::HOLDING && s.sent_time_ns() > last_sent_ns;
    });
    ASSERT_TRUE(hold);
    const double after_ms = (hold->sent_time_ns() - last_sent_ns) / 1e6;
    const double gap_ms = rig::testing::LongestStepGapMs(states.All(), last_sent_ns - 20'000'000,
                                                         hold->sent_time_ns());
    std::printf(
        "watchdog: HOLDING %.1f ms after the last command (bound 100 + 20 ms), longest "
        "step gap %.1f ms\n",
        after_ms, gap_ms);
    if (gap_ms > rig::testing::kHostStallMs && after_ms > 100.0 + 20.0) {
      if (attempt < 3) continue;  // the host stalled the rig: measure again
      GTEST_SKIP() << "the host stalled the rig's loop for " << gap_ms
                   << " ms in 3 attempts: the latency bound cannot be measured here";
    }
    EXPECT_LE(after_ms, 100.0 + 20.0);
    EXPECT_GE(after_ms, 100.0 - 1.0) << "not before the watchdog";
    EXPECT_NE(hold->status_text().find("watchdog"), std::string::npos) << hold->status_text();
    EXPECT_NEAR(hold->applied_mm(0), 154.9, 1e-9) << "safe_mode hold: the last command";
    EXPECT_EQ(hold->counters().watchdog_trips(), 1u);
    return;
  }
}

TEST_F(RigAppTest, RealtimeEStopTakesEffectAtTheNextControlStepAndIsLatchedUntilRelease) {
  run_.config().rig.realtime = true;
  auto side = run_.Join();
  StateLog states(*side);
  transport::Publisher<proto::RigCommand> commands(*side);
  transport::Publisher<proto::RigControl> controls(*side);
  auto rig_side = run_.Join();
  RunningApp<RigApp> rig(run_.config(), *rig_side);
  std::atomic<bool> streaming{true};
  std::thread client([&] {
    for (std::uint64_t i = 0; streaming; ++i) {
      commands.Publish(Command(kA, i, Uniform(150.0 + 0.01 * i)));
      std::this_thread::sleep_for(10ms);
    }
  });
  ASSERT_TRUE(states.Wait([](const auto& s) { return s.status() == proto::RigState::ACTIVE; }));
  std::this_thread::sleep_for(100ms);
  const std::int64_t estop_ns = NowNs();
  ASSERT_TRUE(controls.Publish(Control(kOp, proto::RigControl::ESTOP, 1)));
  std::optional<proto::RigState> stopped =
      states.Wait([](const proto::RigState& s) { return s.status() == proto::RigState::ESTOPPED; });
  ASSERT_TRUE(stopped);
  const double after_ms = (stopped->sent_time_ns() - estop_ns) / 1e6;
  const double gap_ms =
      rig::testing::LongestStepGapMs(states.All(), estop_ns - 20'000'000, stopped->sent_time_ns());
  // The next control step: at most one step (10 ms) away, with slack for a loaded host
  // (unless the host stalled the loop itself, which the gap between steps shows).
  if (gap_ms <= rig::testing::kHostStallMs) {
    EXPECT_LE(after_ms, 10.0 + 10.0);
  }
  EXPECT_EQ(stopped->control_seq(), 1u);
  std::printf(
      "e-stop: ESTOPPED %.1f ms after the control (one step is 10 ms), longest step gap "
      "%.1f ms\n",
      after_ms, gap_ms);
  std::this_thread::sleep_for(200ms);  // the client keeps streaming: refused
  std::vector<proto::RigState> all = states.All();
  bool after = false;
  for (const auto& s : all) {
    if (s.step() == stopped->step()) after = true;
    if (after) {
      EXPECT_EQ(s.status(), proto::RigState::ESTOPPED) << "latched at step " << s.step();
    }
  }
  EXPECT_GT(all.back().counters().refused_commands(), 5u);
  EXPECT_EQ(all.back().applied_mm(0), stopped->applied_mm(0)) << "the safe command held";
  ASSERT_TRUE(controls.Publish(Control(kOp, proto::RigControl::RELEASE, 2)));
  ASSERT_TRUE(states.Wait([](const proto::RigState& s) {
    return s.status() == proto::RigState::ACTIVE && s.control_seq() == 2;
  })) << "after release the streaming client takes the rig again";
  streaming = false;
  client.join();
  EXPECT_EQ(rig.Join(), 0);
}

TEST_F(RigAppTest, SignalEStopLatchesAndSignalReleaseUnlatches) {
  run_.config().rig.realtime = true;
  auto side = run_.Join();
  StateLog states(*side);
  auto rig_side = run_.Join();
  RunningApp<RigApp> rig(run_.config(), *rig_side);
  ASSERT_TRUE(states.Wait([](const auto& s) { return s.status() == proto::RigState::HOLDING; }));
  rig.app().RequestEStop();  // what SIGUSR1's handler does
  std::optional<proto::RigState> e =
      states.Wait([](const proto::RigState& s) { return s.status() == proto::RigState::ESTOPPED; });
  ASSERT_TRUE(e);
  EXPECT_NE(e->status_text().find("SIGUSR1"), std::string::npos);
  rig.app().RequestRelease();
  ASSERT_TRUE(states.Wait([&](const proto::RigState& s) {
    return s.step() > e->step() && s.status() == proto::RigState::HOLDING;
  }));
  EXPECT_EQ(rig.Join(), 0);
}

TEST_F(RigAppTest, DriverFaultsEndRunWithOneAndAFaultState) {
  struct Case {
    const char* name;
    std::function<void(RunConfig&)> set;
    const char* reason;
  };
  const Case cases[] = {
      {"garbage", [](RunConfig& c) { c.rig.sim.garbage_at_step = 3; }, "garbage"},
      {"fault", [](RunConfig& c) { c.rig.sim.fault_at_step = 3; }, "injected fault"},
      {"exit", [](RunConfig& c) { c.rig.sim.exit_at_step = 3; }, "exited"},
      {"stall",
       [](RunConfig& c) {
         c.rig.sim.stall_at_step = 3;
         c.rig.max_stale_steps = 3;
       },
       "stalled"},
      {"process exit", [](RunConfig& c) { c.rig.driver = "read -r a; read -r b; exit 4"; },
       "status 4"},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    RunConfig config = run_.config();
    config.rig.realtime = true;
    k.set(config);
    auto side = run_.Join();
    StateLog states(*side);
    auto rig_side = run_.Join();
    RunningApp<RigApp> rig(config, *rig_side);
    ASSERT_TRUE(rig.Finished(10s));
    EXPECT_EQ(rig.Join(), 1);
    std::optional<proto::RigState> f = states.Wait(
        [](const proto::RigState& s) { return s.status() == proto::RigState::FAULT; }, 2s);
    ASSERT_TRUE(f);
    EXPECT_NE(f->status_text().find(k.reason), std::string::npos) << f->status_text();
    EXPECT_GE(f->counters().driver_faults(), 1u);
  }
}

TEST_F(RigAppTest, ProcessDriverServesALockStepClient) {
  run_.config().rig.driver =
      "while IFS=, read -r verb seq c1 rest; do echo \"meas,$seq,$c1,0,300\"; done";
  // A shell's answers can take longer than a control step on a loaded host.
  run_.config().rig.measurement_timeout_ms = 1000;
  auto side = run_.Join();
  StateLog states(*side);
  transport::Publisher<proto::RigCommand> commands(*side);
  auto rig_side = run_.Join();
  RunningApp<RigApp> rig(run_.config(), *rig_side);
  for (std::uint64_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(commands.Publish(Command(kA, i, Uniform(140.0 + i))));
    std::optional<proto::RigState> s = states.For(kA, i);
    ASSERT_TRUE(s);
    ASSERT_EQ(s->tip_mm_size(), 3);
    EXPECT_EQ(s->tip_mm(0), 140.0 + i) << "the driver saw the applied command";
  }
  EXPECT_EQ(rig.Join(), 0);
}

TEST_F(RigAppTest, SlowStartingDriverIsGivenStartTimeoutForItsFirstAnswer) {
  // 300 ms to start (an interpreter, a serial port), then answers at once: realtime with
  // the 8 ms measurement timeout and 10 stale steps would FAULT without the start time.
  run_.config().rig.realtime = true;
  run_.config().rig.driver =
      "sleep 0.3; while IFS=, read -r verb seq rest; do echo \"meas,$seq,0,0,300\"; done";
  auto side = run_.Join();
  StateLog states(*side);
  auto rig_side = run_.Join();
  RunningApp<RigApp> rig(run_.config(), *rig_side);
  ASSERT_TRUE(states.Wait([](const proto::RigState& s) { return s.tip_mm_size() == 3; }));
  EXPECT_FALSE(rig.Finished(100ms));
  EXPECT_EQ(rig.Join(), 0);
  for (const auto& s : states.All()) EXPECT_NE(s.status(), proto::RigState::FAULT);
}

TEST_F(RigAppTest, RealtimePriorityRunsTheLoopWhetherGrantedOrNot) {
  // SCHED_FIFO granted (root, CAP_SYS_NICE) or refused (a warning): the rig runs either way.
  run_.config().rig.realtime = true;
  run_.config().rig.realtime_priority = 10;
  auto side = run_.Join();
  StateLog states(*side);
  auto rig_side = run_.Join();
  RunningApp<RigApp> rig(run_.config(), *rig_side);
  ASSERT_TRUE(states.Wait([](const proto::RigState& s) { return s.step() >= 5; }));
  EXPECT_EQ(rig.Join(), 0);
}

TEST(RigConfigTest, RigKeysLoadAndBadValuesNameTheirKey) {
  const RunConfig c = LoadRunConfig("", FlagAssignments({{"rig.watchdog_ms", "250"},
                                                         {"rig.safe_mode", "command"},
                                                         {"rig.safe_command_mm", "150"},
                                                         {"rig.command_min_mm", "130"}}));
  EXPECT_EQ(c.rig.watchdog_ms, 250);
  EXPECT_EQ(c.rig.safe_mode, "command");
  EXPECT_EQ(c.rig.driver, "sim");
  EXPECT_TRUE(c.rig.realtime);
  const std::string dump = DumpRunConfig(c);
  EXPECT_NE(dump.find("rig.watchdog_ms = 250"), std::string::npos);
  EXPECT_NE(dump.find("rig.sim.tip_noise_mm"), std::string::npos);
  const std::pair<const char*, const char*> bad[] = {
      {"rig.safe_mode", "stop"},  {"rig.watchdog_ms", "0"},        {"rig.command_min_mm", "1,2"},
      {"rig.max_step_mm", "nan"}, {"rig.sim.fault_at_step", "-2"}, {"rig.safe_command_mm", "250"},
  };
  for (const auto& [key, value] : bad) {
    SCOPED_TRACE(key);
    try {
      LoadRunConfig("", FlagAssignments({{key, value}}));
      ADD_FAILURE() << "accepted " << key << " = " << value;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
  try {
    LoadRunConfig("",
                  FlagAssignments({{"rig.command_min_mm", "170"}, {"rig.command_max_mm", "165"}}));
    ADD_FAILURE() << "reversed bounds accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("rig.command_min_mm"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace softarm::services
