// A stand-in for `softarm drive` in tests/rig: streams RigCommands at the control rate
// over DDS on loopback until it is killed, and keeps the unix ns of its latest publish
// in a file (a fixed-width number, rewritten in place), so a test that SIGKILLs it
// knows when the last command left.
//
// Usage: rig_stream_client RUN_ID DOMAIN OUT_FILE
#include <fcntl.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "libs/transport/pubsub.h"
#include "libs/transport/transport.h"
#include "tests/rig/rig_test_support.h"

int main(int argc, char** argv) {
  using namespace softarm;
  if (argc != 4) {
    std::fprintf(stderr, "usage: rig_stream_client RUN_ID DOMAIN OUT_FILE\n");
    return 2;
  }
  transport::TransportSettings s;
  s.backend = transport::Backend::kFastDds;
  s.loopback_only = true;
  s.domain_id = static_cast<std::uint32_t>(std::stoul(argv[2]));
  s.run_id = argv[1];
  const int out = ::open(argv[3], O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (out < 0) return 1;
  auto participant = transport::CreateParticipant(s);
  transport::Publisher<proto::RigCommand> commands(*participant);
  commands.WaitForMatched(1, std::chrono::seconds(20));
  const proto::ProcessIdentity me =
      rig::testing::ClientIdentity("stream-client", "5" + std::string(31, '0') /* 32 hex digits */);
  timespec next{};
  ::clock_gettime(CLOCK_MONOTONIC, &next);
  for (std::uint64_t i = 0;; ++i) {
    commands.Publish(rig::testing::Command(me, i, {150, 160, 170, 160, 150, 160}));
    timespec now{};
    ::clock_gettime(CLOCK_REALTIME, &now);
    char line[32];
    const int n = std::snprintf(line, sizeof(line), "%020lld\n",
                                static_cast<long long>(now.tv_sec) * 1000000000LL + now.tv_nsec);
    if (::pwrite(out, line, static_cast<std::size_t>(n), 0) != n) return 1;
    next.tv_nsec += 10'000'000;
    if (next.tv_nsec >= 1'000'000'000) {
      next.tv_nsec -= 1'000'000'000;
      ++next.tv_sec;
    }
    ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
}
