// softarm-rig as its own process over real DDS on loopback: a lock-step client's
// commands are answered by states, one per command, and a stop signal ends it with the
// safe command and exit 0.
#include <gtest/gtest.h>

#include <filesystem>
#include <optional>

#include "libs/transport/pubsub.h"
#include "libs/transport/transport.h"
#include "tests/rig/rig_test_support.h"

namespace softarm::rig {
namespace {

using namespace std::chrono_literals;
using testing::Child;

std::string RunId() { return "rigdds" + std::to_string(::getpid()); }

transport::TransportSettings Loopback(const std::string& run_id) {
  transport::TransportSettings s;
  s.backend = transport::Backend::kFastDds;
  s.loopback_only = true;
  s.domain_id = 97;
  s.run_id = run_id;
  return s;
}

std::vector<std::string> RigArgs(const std::string& run_id, std::vector<std::string> extra) {
  const auto root = std::filesystem::temp_directory_path() / ("softarm_rig_" + run_id);
  std::vector<std::string> args = {SOFTARM_RIG_BIN,
                                   "--run.id",
                                   run_id,
                                   "--run.root",
                                   root.string(),
                                   "--transport.dds",
                                   "fastdds",
                                   "--transport.loopback_only",
                                   "true",
                                   "--transport.domain_id",
                                   "97",
                                   "--rig.driver",
                                   "sim"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

// The next state answering `client_seq` of our client, within `timeout`.
std::optional<proto::RigState> StateFor(transport::Subscriber<proto::RigState>& states,
                                        const std::string& incarnation, std::uint64_t client_seq,
                                        std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    std::optional<proto::RigState> s = states.WaitFor(50ms);
    if (s && s->client_incarnation() == incarnation && s->client_seq() == client_seq) return s;
  }
  return std::nullopt;
}

TEST(RigDdsTest, LockStepRigAnswersEveryCommandWithAStateAndStopsCleanly) {
  const std::string run_id = RunId();
  Child rig(RigArgs(run_id, {"--rig.realtime", "false", "--rig.max_step_mm", "0"}));
  auto participant = transport::CreateParticipant(Loopback(run_id));
  transport::Subscriber<proto::RigState> states(*participant);
  transport::Publisher<proto::RigCommand> commands(*participant);
  ASSERT_TRUE(commands.WaitForMatched(1, 20s)) << "softarm-rig did not join";
  ASSERT_TRUE(states.WaitForMatched(1, 20s));

  const proto::ProcessIdentity me =
      testing::ClientIdentity("dds-test", "00112233445566778899aabbccddeeff");
  for (std::uint64_t i = 0; i < 5; ++i) {
    const Commands c = {160.0 + i, 160.0, 160.0, 160.0, 160.0, 160.0 - i};
    std::optional<proto::RigState> s;
    // The first command may race discovery of our writer by the rig's reader: resend.
    for (int attempt = 0; attempt < 20 && !s; ++attempt) {
      ASSERT_TRUE(commands.Publish(testing::Command(me, i, c, i == 4)));
      s = StateFor(states, me.incarnation(), i, i == 0 ? 500ms : 5s);
      if (i > 0) break;
    }
    ASSERT_TRUE(s) << "no state for command " << i;
    EXPECT_EQ(s->status(), proto::RigState::ACTIVE);
    ASSERT_EQ(s->applied_mm_size(), 6);
    EXPECT_DOUBLE_EQ(s->applied_mm(0), c[0]);
    EXPECT_DOUBLE_EQ(s->applied_mm(5), c[5]);
    EXPECT_EQ(s->tip_mm_size(), 3);
  }
  rig.Signal(SIGTERM);
  EXPECT_EQ(rig.WaitExit(10s), 0);
}

TEST(RigDdsTest, SimulatedDriverDeathEndsTheRigWithAFaultStateAndExitOne) {
  const std::string run_id = RunId() + "x";
  Child rig(RigArgs(run_id, {"--rig.realtime", "true", "--rig.sim.exit_at_step", "300"}));
  auto participant = transport::CreateParticipant(Loopback(run_id));
  transport::Subscriber<proto::RigState> states(*participant);
  ASSERT_TRUE(states.WaitForMatched(1, 20s));
  bool fault = false;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!fault && std::chrono::steady_clock::now() < deadline) {
    if (std::optional<proto::RigState> s = states.WaitFor(100ms)) {
      fault = s->status() == proto::RigState::FAULT;
      if (fault) {
        EXPECT_NE(s->status_text().find("exited"), std::string::npos) << s->status_text();
      }
    }
  }
  EXPECT_TRUE(fault);
  EXPECT_EQ(rig.WaitExit(10s), 1);
}

}  // namespace
}  // namespace softarm::rig
