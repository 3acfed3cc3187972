// Cross-vendor, cross-process checks: transport_peer with one backend publishes (or
// serves), a second transport_peer with the other backend subscribes (or calls), for
// every topic, including 2 MB weights and 2 MB policy replies.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <tuple>
#include <vector>

#include "libs/transport/transport.h"
#include "tests/transport/test_support.h"

extern char** environ;

namespace softarm::transport {
namespace {

pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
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

struct Case {
  std::string topic;
  int count;
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.topic << " x" << c.count; }

class InteropTest : public ::testing::TestWithParam<std::tuple<Case, Backend>> {};

TEST_P(InteropTest, OtherVendorReceivesEverything) {
  const auto& [c, writer_backend] = GetParam();
  const Backend reader_backend =
      writer_backend == Backend::kFastDds ? Backend::kCycloneDds : Backend::kFastDds;
  const TransportSettings s = testing::LoopbackSettings(writer_backend);
  const bool policy = c.topic == "policy";
  auto args = [&](Backend b, const std::string& role) {
    return std::vector<std::string>{TRANSPORT_PEER_PATH,
                                    "--dds",
                                    std::string(BackendName(b)),
                                    "--role",
                                    role,
                                    "--topic",
                                    c.topic,
                                    "--domain",
                                    std::to_string(s.domain_id),
                                    "--run-id",
                                    s.run_id,
                                    "--count",
                                    std::to_string(c.count),
                                    "--bytes",
                                    std::to_string(2u << 20),
                                    "--timeout-ms",
                                    "25000"};
  };
  const pid_t reader = Spawn(args(reader_backend, policy ? "client" : "sub"));
  ASSERT_GT(reader, 0);
  const pid_t writer = Spawn(args(writer_backend, policy ? "server" : "pub"));
  ASSERT_GT(writer, 0);
  EXPECT_EQ(Wait(reader), 0) << (policy ? "client" : "subscriber") << " on "
                             << BackendName(reader_backend);
  // The reader is done: tell the writer to finish rather than wait for it to notice.
  kill(writer, SIGTERM);
  EXPECT_EQ(Wait(writer), 0) << (policy ? "server" : "publisher") << " on "
                             << BackendName(writer_backend);
}

INSTANTIATE_TEST_SUITE_P(
    AllTopics, InteropTest,
    ::testing::Combine(::testing::Values(Case{"transitions", 50}, Case{"weights", 3},
                                         Case{"metrics", 1}, Case{"eval_reports", 5},
                                         Case{"policy", 3}),
                       ::testing::Values(Backend::kFastDds, Backend::kCycloneDds)),
    [](const auto& info) {
      return std::get<0>(info.param).topic + "_from_" +
             std::string(BackendName(std::get<1>(info.param)));
    });

}  // namespace
}  // namespace softarm::transport
