// DDS Security over both vendors, each participant in its own process (secure_peer;
// Cyclone 0.10's access-control plugin keeps one local permissions document per
// process), over loopback:
// - with their roles' identities, weights flow learner -> worker and transitions
//   worker -> learner;
// - a participant without security, or with an identity of another CA, receives
//   nothing from the run, and the run receives nothing from it;
// - a worker identity cannot create a weights writer (its permissions grant none);
// - an expired identity cannot join.
// MixedVendors: the two vendors with security, both directions (see docs/security.md).
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "libs/security/pki.h"
#include "tests/transport/test_support.h"

extern char** environ;

namespace softarm::transport {
namespace {

namespace fs = std::filesystem;

// Two deployments: `main` (workers 0 and 1, worker-1 expired) and `other` (another CA).
struct Dirs {
  std::string main, other;
};

const Dirs& SecurityDirs() {
  static const Dirs dirs = [] {
    Dirs d;
    const fs::path base =
        fs::temp_directory_path() / ("softarm_sectest_" + std::to_string(::getpid()));
    std::error_code ec;
    fs::remove_all(base, ec);
    fs::create_directories(base);
    security::InitOptions o;
    o.workers = 2;
    o.expired = {"worker-1"};
    o.dir = d.main = (base / "main").string();
    security::InitSecurityDir(o);
    o.expired.clear();
    o.dir = d.other = (base / "other").string();
    security::InitSecurityDir(o);
    // Removed when the test program ends (both suites use them).
    static std::string to_remove;
    to_remove = base.string();
    std::atexit([] {
      std::error_code ignored;
      fs::remove_all(to_remove, ignored);
    });
    return d;
  }();
  return dirs;
}

struct Peer {
  Backend backend;
  std::string role;   // pub or sub
  std::string topic;  // weights or transitions
  std::string dir;    // empty: no security
  std::string identity;
};

pid_t Spawn(const Peer& p, const TransportSettings& s, int timeout_ms) {
  std::vector<std::string> args = {SECURE_PEER_PATH,
                                   "--dds",
                                   std::string(BackendName(p.backend)),
                                   "--role",
                                   p.role,
                                   "--topic",
                                   p.topic,
                                   "--domain",
                                   std::to_string(s.domain_id),
                                   "--run-id",
                                   s.run_id,
                                   "--timeout-ms",
                                   std::to_string(timeout_ms)};
  if (!p.dir.empty()) args.insert(args.end(), {"--dir", p.dir, "--identity", p.identity});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Runs a publisher and a subscriber; returns the subscriber's exit status (0: received,
// 1: nothing within `timeout_ms`), after checking the publisher ran (exit 0).
int PubSub(const Peer& pub, const Peer& sub, int timeout_ms) {
  const TransportSettings s = testing::LoopbackSettings(pub.backend);
  const pid_t p = Spawn(pub, s, timeout_ms + 5000);
  const pid_t r = Spawn(sub, s, timeout_ms);
  EXPECT_GT(p, 0);
  EXPECT_GT(r, 0);
  const int sub_rc = Wait(r);
  kill(p, SIGTERM);
  EXPECT_EQ(Wait(p), 0) << "publisher " << pub.identity << " on " << BackendName(pub.backend);
  return sub_rc;
}

// Exit status of one peer alone (creation refusals: 3 participant, 4 writer/reader).
int Alone(const Peer& peer) {
  const TransportSettings s = testing::LoopbackSettings(peer.backend);
  return Wait(Spawn(peer, s, 2000));
}

class SecureTransportTest : public ::testing::TestWithParam<Backend> {};

TEST_P(SecureTransportTest, WeightsAndTransitionsFlowBetweenTheirRoles) {
  const Dirs& d = SecurityDirs();
  const Backend b = GetParam();
  EXPECT_EQ(PubSub({b, "pub", "weights", d.main, "learner"},
                   {b, "sub", "weights", d.main, "worker-0"}, 20000),
            0)
      << "secure weights did not reach the worker";
  EXPECT_EQ(PubSub({b, "pub", "transitions", d.main, "worker-0"},
                   {b, "sub", "transitions", d.main, "learner"}, 20000),
            0)
      << "secure transitions did not reach the learner";
}

TEST_P(SecureTransportTest, ParticipantWithoutSecurityGetsNothingAndGivesNothing) {
  const Dirs& d = SecurityDirs();
  const Backend b = GetParam();
  EXPECT_EQ(PubSub({b, "pub", "weights", d.main, "learner"}, {b, "sub", "weights", "", ""}, 5000),
            1)
      << "a participant without security received the learner's weights";
  EXPECT_EQ(
      PubSub({b, "pub", "transitions", "", ""}, {b, "sub", "transitions", d.main, "learner"}, 5000),
      1)
      << "the learner took transitions from a participant without security";
}

TEST_P(SecureTransportTest, IdentityOfAnotherCaGetsNothingAndGivesNothing) {
  const Dirs& d = SecurityDirs();
  const Backend b = GetParam();
  // worker-0 of the other deployment: same name, same grants, wrong CA.
  EXPECT_EQ(PubSub({b, "pub", "weights", d.main, "learner"},
                   {b, "sub", "weights", d.other, "worker-0"}, 5000),
            1)
      << "a foreign identity received the learner's weights";
  EXPECT_EQ(PubSub({b, "pub", "transitions", d.other, "worker-0"},
                   {b, "sub", "transitions", d.main, "learner"}, 5000),
            1)
      << "the learner took transitions from a foreign identity";
}

TEST_P(SecureTransportTest, OnlyTheLearnerMayPublishWeights) {
  const Dirs& d = SecurityDirs();
  const Backend b = GetParam();
  EXPECT_EQ(Alone({b, "pub", "weights", d.main, "worker-0"}), 4);
  EXPECT_EQ(Alone({b, "pub", "weights", d.main, "evaluator"}), 4);
  EXPECT_EQ(Alone({b, "pub", "weights", d.main, "operator"}), 4);
  EXPECT_EQ(Alone({b, "pub", "transitions", d.main, "learner"}), 4);
  EXPECT_EQ(Alone({b, "sub", "transitions", d.main, "operator"}), 4);
  // The refusals are specific: the same identities may do what they are granted.
  EXPECT_EQ(Alone({b, "sub", "weights", d.main, "evaluator"}), 1);  // ran, nobody publishing
}

TEST_P(SecureTransportTest, ExpiredIdentityCannotJoin) {
  const Dirs& d = SecurityDirs();
  EXPECT_EQ(Alone({GetParam(), "sub", "weights", d.main, "worker-1"}), 3);
}

INSTANTIATE_TEST_SUITE_P(Vendors, SecureTransportTest,
                         ::testing::Values(Backend::kFastDds, Backend::kCycloneDds),
                         [](const auto& info) { return std::string(BackendName(info.param)); });

// Mixed vendors with security. Fast DDS 2.9.1 always starts a handshake with
// DH+MODP-2048-256 and sends its public key as raw bytes, which Cyclone 0.10.2 cannot
// decode ("Begin handshake reply failed: Failed to convert octet sequence to ASN1
// integer"); only a handshake Cyclone starts (ECDH) completes. A Fast DDS learner that
// is up first is the one that starts: its weights never reach a Cyclone worker (6 of 6
// runs here; the other way round, a Cyclone learner first, 3 of 4 runs delivered). This
// test pins the failing direction, so it fails, and says so, if a vendor fix makes it
// work; `softarm train` refuses secure mixed-vendor runs (docs/security.md).
TEST(MixedVendorTest, FastDdsLearnerToCycloneWorkerDoesNotCompleteTheHandshake) {
  const Dirs& d = SecurityDirs();
  const int rc = PubSub({Backend::kFastDds, "pub", "weights", d.main, "learner"},
                        {Backend::kCycloneDds, "sub", "weights", d.main, "worker-0"}, 15000);
  EXPECT_EQ(rc, 1) << "secure weights went from Fast DDS to Cyclone DDS: the handshake now "
                      "completes in this direction; revisit docs/security.md and the refusal "
                      "of secure mixed-vendor runs in softarm train";
}

}  // namespace
}  // namespace softarm::transport
