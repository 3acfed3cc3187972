// ProcessDriver with small shell (and Python) drivers: an echo driver answers every
// SEQ; a driver that stalls, exits, writes garbage or reports a fault is detected and
// said; late answers are skipped; Stop() ends even a driver that ignores its EOF; and no
// other process holds a driver's stdin.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>

#include "libs/rig/driver.h"

namespace softarm::rig {
namespace {

using namespace std::chrono_literals;
using Clock = Driver::Clock;

const Commands kC = {160, 161, 162, 163, 164, 165};
constexpr char kEcho[] =
    "while IFS=, read -r verb seq rest; do echo \"meas,$seq,1.5,-2,$seq\"; done";

TEST(ProcessDriverTest, EchoDriverAnswersEverySeq) {
  ProcessDriver d(kEcho);
  ASSERT_TRUE(d.Start().ok());
  for (std::uint64_t seq = 0; seq < 50; ++seq) {
    ASSERT_TRUE(d.Send(seq, kC).ok());
    auto r = d.Receive(seq, Clock::now() + 2s);
    ASSERT_TRUE(r.ok()) << r.error().message();
    const auto& m = std::get<Measurement>(*r);
    EXPECT_EQ(m.seq, seq);
    EXPECT_EQ(m.tip_mm[2], static_cast<double>(seq));
  }
  d.Stop();
}

TEST(ProcessDriverTest, DriverSeesExactlyTheCommandLine) {
  const auto out = std::filesystem::temp_directory_path() /
                   ("softarm_rig_cmds_" + std::to_string(::getpid()) + ".txt");
  ProcessDriver d("while read -r l; do echo \"$l\" >> '" + out.string() +
                  "'; echo \"meas,${l#cmd,}\" | cut -d, -f1-5; done");
  ASSERT_TRUE(d.Start().ok());
  ASSERT_TRUE(d.Send(0, kC).ok());
  ASSERT_TRUE(d.Receive(0, Clock::now() + 2s).ok());
  d.Stop();
  std::string text;
  {
    FILE* f = std::fopen(out.c_str(), "r");
    ASSERT_NE(f, nullptr);
    char buf[256];
    while (std::fgets(buf, sizeof(buf), f)) text += buf;
    std::fclose(f);
  }
  std::filesystem::remove(out);
  EXPECT_EQ(text, "cmd,0,160,161,162,163,164,165\n");
}

TEST(ProcessDriverTest, StallingDriverTimesOutAsUnavailable) {
  ProcessDriver d("read -r l; sleep 30");
  ASSERT_TRUE(d.Start().ok());
  ASSERT_TRUE(d.Send(0, kC).ok());
  const auto t = Clock::now();
  auto r = d.Receive(0, t + 50ms);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), util::ErrorCode::kUnavailable);
  EXPECT_GE(Clock::now() - t, 50ms);
  EXPECT_LT(Clock::now() - t, 2s);
  const auto s = Clock::now();
  d.Stop();
  EXPECT_LT(Clock::now() - s, 2s) << "Stop() kills the group of a driver that keeps sleeping";
}

TEST(ProcessDriverTest, ExitingDriverIsDetectedWithItsStatus) {
  ProcessDriver d("read -r l; exit 3");
  ASSERT_TRUE(d.Start().ok());
  ASSERT_TRUE(d.Send(0, kC).ok());
  auto r = d.Receive(0, Clock::now() + 5s);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code(), util::ErrorCode::kIo);
  EXPECT_NE(r.error().message().find("exited with status 3"), std::string::npos)
      << r.error().message();
  // Writing to it now fails too, and does not kill the test with SIGPIPE.
  EXPECT_FALSE(d.Send(1, kC).ok());
}

TEST(ProcessDriverTest, KilledDriverIsDetectedWithItsSignal) {
  ProcessDriver d("exec sleep 30");
  ASSERT_TRUE(d.Start().ok());
  std::this_thread::sleep_for(50ms);
  ::kill(d.pid(), SIGKILL);
  auto r = d.Receive(0, Clock::now() + 5s);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message().find("signal 9"), std::string::npos) << r.error().message();
}

TEST(ProcessDriverTest, GarbageOverLongAndFutureSeqAreBadInput) {
  const char* drivers[] = {
      "read -r l; echo 'hello there'; sleep 5",
      "read -r l; echo 'meas,0,nan,2,3'; sleep 5",
      "read -r l; echo 'meas,7,1,2,3'; sleep 5",
      "read -r l; head -c 5000 /dev/zero | tr '\\0' '1'; sleep 5",
  };
  for (const char* script : drivers) {
    ProcessDriver d(script);
    ASSERT_TRUE(d.Start().ok());
    ASSERT_TRUE(d.Send(0, kC).ok());
    auto r = d.Receive(0, Clock::now() + 5s);
    ASSERT_FALSE(r.ok()) << script;
    EXPECT_EQ(r.error().code(), util::ErrorCode::kBadInput) << script;
    EXPECT_NE(r.error().message().find("garbage"), std::string::npos) << r.error().message();
  }
}

TEST(ProcessDriverTest, FaultLineIsAReplyWithItsText) {
  ProcessDriver d("read -r l; echo 'fault,0,pump pressure low'; sleep 5");
  ASSERT_TRUE(d.Start().ok());
  ASSERT_TRUE(d.Send(0, kC).ok());
  auto r = d.Receive(0, Clock::now() + 5s);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(std::get<DriverFault>(*r).text, "pump pressure low");
}

TEST(ProcessDriverTest, LateAnswerIsSkippedAndTheCurrentOneTaken) {
  // Answers SEQ 0 only after the second command arrives, then both.
  ProcessDriver d("read -r a; read -r b; echo 'meas,0,1,1,1'; echo 'meas,1,2,2,2'; sleep 5");
  ASSERT_TRUE(d.Start().ok());
  ASSERT_TRUE(d.Send(0, kC).ok());
  EXPECT_FALSE(d.Receive(0, Clock::now() + 30ms).ok());
  ASSERT_TRUE(d.Send(1, kC).ok());
  auto r = d.Receive(1, Clock::now() + 5s);
  ASSERT_TRUE(r.ok()) << r.error().message();
  EXPECT_EQ(std::get<Measurement>(*r).tip_mm[0], 2.0);
  EXPECT_EQ(d.late_replies(), 1u);
}

TEST(ProcessDriverTest, PythonDriverSpeaksTheProtocol) {
  if (::access("/usr/bin/python3", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/python3";
  ProcessDriver d(
      "exec /usr/bin/python3 -u -c \"import sys\n"
      "for line in sys.stdin:\n"
      "    f = line.strip().split(',')\n"
      "    print('meas,%s,%s,0,0,%s' % (f[1], f[2], ','.join(f[2:8])))\"");
  ASSERT_TRUE(d.Start().ok());
  for (std::uint64_t seq = 0; seq < 5; ++seq) {
    ASSERT_TRUE(d.Send(seq, kC).ok());
    auto r = d.Receive(seq, Clock::now() + 10s);
    ASSERT_TRUE(r.ok()) << r.error().message();
    const auto& m = std::get<Measurement>(*r);
    EXPECT_EQ(m.tip_mm[0], 160.0);
    ASSERT_TRUE(m.lengths_mm);
    EXPECT_EQ(*m.lengths_mm, kC);
  }
}

std::string Link(pid_t pid, int fd) {
  char buf[256];
  const std::string path = "/proc/" + std::to_string(pid) + "/fd/" + std::to_string(fd);
  const ssize_t n = ::readlink(path.c_str(), buf, sizeof(buf) - 1);
  return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
}

TEST(ProcessDriverTest, NoOtherDriverHoldsADriversStdin) {
  ProcessDriver first("exec sleep 30");
  ASSERT_TRUE(first.Start().ok());
  ProcessDriver second("exec sleep 30");
  ASSERT_TRUE(second.Start().ok());
  std::this_thread::sleep_for(100ms);  // both exec'd
  const std::string stdin_pipe = Link(first.pid(), 0);
  ASSERT_TRUE(stdin_pipe.starts_with("pipe:")) << stdin_pipe;
  for (const auto& e :
       std::filesystem::directory_iterator("/proc/" + std::to_string(second.pid()) + "/fd")) {
    const int fd = std::stoi(e.path().filename().string());
    EXPECT_NE(Link(second.pid(), fd), stdin_pipe)
        << "the second driver holds the first's stdin as fd " << fd;
  }
}

}  // namespace
}  // namespace softarm::rig
