// Helpers of the rig tests: a child process (the softarm-rig binary, a stand-in client
// or driver) that a test can signal, SIGKILL and wait for, and the messages a client
// sends.
//
// Contract: Child starts `argv` with fork/exec in its own process group; its
// destructor SIGKILLs the group and reaps it. WaitExit() polls up to a timeout and
// returns the exit status (WEXITSTATUS, 128 + signal) or -1 on timeout.
#ifndef SOFTARM_TESTS_RIG_RIG_TEST_SUPPORT_H_
#define SOFTARM_TESTS_RIG_RIG_TEST_SUPPORT_H_

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "libs/rig/rig_settings.h"
#include "libs/wire/limits.h"
#include "proto/rig.pb.h"

namespace softarm::rig::testing {

class Child {
 public:
  explicit Child(std::vector<std::string> argv) {
    std::vector<char*> args;
    for (std::string& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::setpgid(pid_, pid_);
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      ::kill(-pid_, SIGKILL);
      int status;
      ::waitpid(pid_, &status, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  void Signal(int sig) const { ::kill(pid_, sig); }

  int WaitExit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        reaped_ = true;
        if (WIFEXITED(status)) return WEXITSTATUS(status);
        if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
        return -2;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
};

// The longest gap between consecutive steps' sent_time_ns among `states` whose
// sent_time_ns lies in [from_ns, to_ns], ms. Over 20 ms (two control steps) the host
// stalled the rig (a loaded machine), and a latency measured across it says nothing of
// the rig's logic: the timing tests then retry, and skip if it keeps happening.
inline double LongestStepGapMs(const std::vector<proto::RigState>& states, std::int64_t from_ns,
                               std::int64_t to_ns) {
  double longest = 0;
  std::int64_t prev = 0;
  for (const proto::RigState& s : states) {
    if (s.sent_time_ns() < from_ns || s.sent_time_ns() > to_ns) continue;
    if (prev != 0) longest = std::max(longest, (s.sent_time_ns() - prev) / 1e6);
    prev = s.sent_time_ns();
  }
  return longest;
}
inline constexpr double kHostStallMs = 20.0;

inline proto::ProcessIdentity ClientIdentity(const std::string& name,
                                             const std::string& incarnation) {
  proto::ProcessIdentity id;
  id.set_role("cli");
  id.set_name(name);
  id.set_host("test");
  id.set_pid(1);
  id.set_incarnation(incarnation);
  return id;
}

inline proto::RigCommand Command(const proto::ProcessIdentity& sender, std::uint64_t seq,
                                 const Commands& c, bool last = false) {
  proto::RigCommand m;
  m.set_schema_version(wire::kSchemaVersion);
  *m.mutable_sender() = sender;
  m.set_client_seq(seq);
  for (double v : c) m.add_commands_mm(v);
  m.set_last(last);
  return m;
}

inline proto::RigControl Control(const proto::ProcessIdentity& sender,
                                 proto::RigControl::Action action, std::uint64_t seq) {
  proto::RigControl m;
  m.set_schema_version(wire::kSchemaVersion);
  *m.mutable_sender() = sender;
  m.set_action(action);
  m.set_reason("test");
  m.set_control_seq(seq);
  return m;
}

}  // namespace softarm::rig::testing

#endif  // SOFTARM_TESTS_RIG_RIG_TEST_SUPPORT_H_
