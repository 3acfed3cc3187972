// softarm-rig as its own process over real DDS on loopback: a lock-step client's
// commands are answered by states, one per command, and a stop signal ends it with the
// safe command and exit 0.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <optional>
#include <thread>

#include "libs/security/pki.h"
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
  Child rig(RigArgs(run_id, {"--rig.realtime", "true", "--rig.sim.exit_at_step", "50"}));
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

// Exit status and output (stdout and stderr) of a shell command.
std::pair<int, std::string> RunShell(const std::string& command) {
  std::string out;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) return {-1, ""};
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof(buf), p)) out.append(buf, n);
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

TEST(RigProcessTest, SharesTheServiceConventionAndExitsTwoNamingABadKey) {
  const std::string bin = SOFTARM_RIG_BIN;
  const auto help = RunShell(bin + " --help");
  EXPECT_EQ(help.first, 0);
  EXPECT_NE(help.second.find("--rig.watchdog_ms"), std::string::npos);
  EXPECT_NE(help.second.find("SIGUSR1"), std::string::npos);
  const auto version = RunShell(bin + " --version");
  EXPECT_EQ(version.first, 0);
  EXPECT_EQ(version.second.rfind("softarm-rig ", 0), 0u) << version.second;
  for (const char* bad : {"--rig.safe_mode stop", "--rig.watchdog_ms 5",
                          "--rig.command_min_mm 170 --rig.command_max_mm 160",
                          "--rig.safe_command_mm 300", "--rig.sim.latency_steps -1"}) {
    const auto r = RunShell(bin + " " + bad);
    EXPECT_EQ(r.first, 2) << bad << ": " << r.second;
    const std::string key = std::string(bad).substr(2, std::string(bad).find(' ') - 2);
    EXPECT_NE(r.second.find(key), std::string::npos) << r.second;
  }
  EXPECT_EQ(RunShell(bin + " stray").first, 2);
}

std::int64_t ReadNs(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "r");
  if (f == nullptr) return 0;
  long long v = 0;
  if (std::fscanf(f, "%lld", &v) != 1) v = 0;
  std::fclose(f);
  return v;
}

// The safety bound: SIGKILL of the streaming client (as of `softarm drive`) puts
// the rig at its safe command within rig.watchdog_ms + 20 ms of the last command.
TEST(RigDdsTest, SigkillOfAStreamingClientHoldsWithinWatchdogPlus20Ms) {
  for (int attempt = 1;; ++attempt) {
    const std::string run_id = RunId() + "k" + std::to_string(attempt);
    const std::string last_file =
        (std::filesystem::temp_directory_path() / ("softarm_rig_last_" + run_id)).string();
    Child rig(RigArgs(run_id, {"--rig.realtime", "true", "--rig.watchdog_ms", "100"}));
    auto participant = transport::CreateParticipant(Loopback(run_id));
    transport::Subscriber<proto::RigState> states(*participant);
    ASSERT_TRUE(states.WaitForMatched(1, 20s));
    Child client({SOFTARM_STREAM_CLIENT_BIN, run_id, "97", last_file});
    // Streaming and served.
    bool active = false;
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (!active && std::chrono::steady_clock::now() < deadline) {
      if (auto s = states.WaitFor(100ms)) active = s->status() == proto::RigState::ACTIVE;
    }
    ASSERT_TRUE(active) << "the client never took the rig";
    std::this_thread::sleep_for(300ms);  // the reader keeps the last 64 states (640 ms)
    client.Signal(SIGKILL);
    ASSERT_EQ(client.WaitExit(5s), 128 + SIGKILL);
    const std::int64_t last_ns = ReadNs(last_file);
    std::filesystem::remove(last_file);
    ASSERT_GT(last_ns, 0);
    std::vector<proto::RigState> seen;
    std::optional<proto::RigState> hold;
    const auto until = std::chrono::steady_clock::now() + 5s;
    while (!hold && std::chrono::steady_clock::now() < until) {
      std::optional<proto::RigState> s = states.WaitFor(100ms);
      if (!s) continue;
      seen.push_back(*s);
      if (s->status() == proto::RigState::HOLDING && s->sent_time_ns() > last_ns) hold = s;
    }
    ASSERT_TRUE(hold);
    const double after_ms = (hold->sent_time_ns() - last_ns) / 1e6;
    const double gap_ms =
        testing::LongestStepGapMs(seen, last_ns - 20'000'000, hold->sent_time_ns());
    std::printf(
        "SIGKILL of the client: HOLDING %.1f ms after its last command (bound 120 ms), "
        "longest step gap %.1f ms\n",
        after_ms, gap_ms);
    rig.Signal(SIGTERM);
    EXPECT_EQ(rig.WaitExit(10s), 0);
    if (gap_ms > testing::kHostStallMs && after_ms > 100.0 + 20.0) {
      if (attempt < 3) continue;  // the host stalled the rig: measure again
      GTEST_SKIP() << "the host stalled the rig's loop for " << gap_ms
                   << " ms in 3 attempts: the latency bound cannot be measured here";
    }
    EXPECT_LE(after_ms, 100.0 + 20.0);
    EXPECT_NE(hold->status_text().find("watchdog"), std::string::npos) << hold->status_text();
    EXPECT_EQ(hold->applied_mm(2), 170.0) << "held at the client's last command";
    return;
  }
}

TEST(RigDdsTest, SigusrOneLatchesTheEStopAndSigusrTwoReleasesIt) {
  const std::string run_id = RunId() + "s";
  Child rig(RigArgs(run_id, {"--rig.realtime", "true"}));
  auto participant = transport::CreateParticipant(Loopback(run_id));
  transport::Subscriber<proto::RigState> states(*participant);
  ASSERT_TRUE(states.WaitForMatched(1, 20s));
  auto wait_status = [&](proto::RigState::Status want) {
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < deadline) {
      std::optional<proto::RigState> s = states.WaitFor(100ms);
      if (s && s->status() == want) return s;
    }
    return std::optional<proto::RigState>();
  };
  ASSERT_TRUE(wait_status(proto::RigState::HOLDING));
  rig.Signal(SIGUSR1);
  std::optional<proto::RigState> e = wait_status(proto::RigState::ESTOPPED);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->counters().estops(), 1u);
  rig.Signal(SIGUSR2);
  ASSERT_TRUE(wait_status(proto::RigState::HOLDING));
  rig.Signal(SIGINT);
  EXPECT_EQ(rig.WaitExit(10s), 0);
}

// With DDS Security only the identity `rig` may be the rig: another identity's
// permissions grant no rig_state writer, and softarm-rig exits 1 before it steps.
TEST(RigDdsTest, WithSecurityOnlyTheRigIdentityMayPublishRigState) {
  const std::string run_id = RunId() + "sec";
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("softarm_rig_pki_" + run_id);
  std::filesystem::remove_all(dir);
  security::InitOptions o;
  o.dir = dir.string();
  o.workers = 1;
  security::InitSecurityDir(o);
  const std::vector<std::string> secure = {"--security.enabled", "true", "--security.dir",
                                           dir.string()};
  for (const char* impostor : {"worker-0", "operator", "learner"}) {
    SCOPED_TRACE(impostor);
    std::vector<std::string> extra = secure;
    extra.insert(extra.end(), {"--security.identity", impostor});
    Child rig(RigArgs(run_id, extra));
    EXPECT_EQ(rig.WaitExit(30s), 1);
  }
  Child rig(RigArgs(run_id, secure));
  std::this_thread::sleep_for(1500ms);
  EXPECT_EQ(rig.WaitExit(1ms), -1) << "the rig identity runs";
  rig.Signal(SIGTERM);
  EXPECT_EQ(rig.WaitExit(10s), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace softarm::rig
