#include "services/train/supervisor.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <thread>

namespace softarm::train {
namespace {

// The convention's exit code for bad flags or configuration (command_line.h kExitUsage).
constexpr int kExitBadConfiguration = 2;

}  // namespace

Supervisor::~Supervisor() { StopAll(std::chrono::milliseconds(3000)); }

void Supervisor::Add(ChildSpec spec) { children_.push_back({std::move(spec)}); }

void Supervisor::Launch(Child& c) {
  std::vector<char*> argv;
  for (std::string& a : c.spec.argv) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Child: its own process group, so a terminal's Ctrl-C reaches the supervisor only
    // and the supervisor decides the order of shutdown.
    ::setpgid(0, 0);
    // A supervisor killed outright (SIGKILL, OOM) must not leave its run training on:
    // the child then gets SIGTERM and stops as on a normal shutdown (final checkpoint).
    // The check after it covers a supervisor that died before the prctl took effect.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(1);
    const int fd = ::open(c.spec.log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
      ::close(fd);
    }
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    ::execv(argv[0], argv.data());
    std::fprintf(stderr, "exec %s failed: %s\n", argv[0], std::strerror(errno));
    ::_exit(127);
  }
  c.pid = pid;
}

void Supervisor::StartAll() {
  for (Child& c : children_) Launch(c);
}

std::vector<std::string> Supervisor::Poll() {
  std::vector<std::string> events;
  const auto now = std::chrono::steady_clock::now();
  for (Child& c : children_) {
    if (c.pid > 0) {
      int status = 0;
      const pid_t r = ::waitpid(c.pid, &status, WNOHANG);
      if (r != c.pid) continue;
      c.pid = -1;
      if (stopping_) continue;
      std::string how = WIFSIGNALED(status)
                            ? "killed by signal " + std::to_string(WTERMSIG(status))
                            : "exited with status " + std::to_string(WEXITSTATUS(status));
      if (WIFEXITED(status) && WEXITSTATUS(status) == kExitBadConfiguration) {
        // The same configuration would fail the same way: restarting only crash-loops.
        c.failed = true;
        c.failure = c.spec.name + " " + how + " (bad configuration; see " + c.spec.log_path + ")";
        events.push_back(c.failure + "; not restarting");
        continue;
      }
      if (c.restarts >= max_restarts_) {
        c.failed = true;
        c.failure = c.spec.name + " " + how + " after " + std::to_string(c.restarts) +
                    " restarts (log: " + c.spec.log_path + ")";
        events.push_back(c.spec.name + " " + how + "; restart limit reached, giving up");
        continue;
      }
      const auto backoff =
          std::chrono::milliseconds(std::min(8000, 500 << std::min(c.restarts, 4)));
      c.restart_at = now + backoff;
      ++c.restarts;
      events.push_back(c.spec.name + " " + how + "; restarting in " +
                       std::to_string(backoff.count()) + " ms (log: " + c.spec.log_path + ")");
    } else if (!c.failed && !stopping_ && c.restart_at != std::chrono::steady_clock::time_point{} &&
               now >= c.restart_at) {
      c.restart_at = {};
      Launch(c);
      events.push_back(c.spec.name + " restarted (pid " + std::to_string(c.pid) + ")");
    }
  }
  return events;
}

void Supervisor::StopAll(std::chrono::milliseconds grace) {
  if (stopping_) return;
  stopping_ = true;
  auto record = [this](const Child& c, int status) {
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
    // SIGTERM is what we sent; a child that dies of it did not get to say otherwise.
    if (WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) return;
    stop_failures_.push_back(c.spec.name +
                             (WIFSIGNALED(status)
                                  ? " was killed by signal " + std::to_string(WTERMSIG(status))
                                  : " exited with status " + std::to_string(WEXITSTATUS(status))) +
                             " while stopping (log: " + c.spec.log_path + ")");
  };
  for (Child& c : children_) {
    if (c.pid > 0) ::kill(c.pid, SIGTERM);
  }
  const auto deadline = std::chrono::steady_clock::now() + grace;
  while (std::chrono::steady_clock::now() < deadline) {
    bool running = false;
    for (Child& c : children_) {
      if (c.pid <= 0) continue;
      int status = 0;
      if (::waitpid(c.pid, &status, WNOHANG) == c.pid) {
        record(c, status);
        c.pid = -1;
      } else {
        running = true;
      }
    }
    if (!running) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (Child& c : children_) {
    if (c.pid > 0) {
      ::kill(c.pid, SIGKILL);
      ::waitpid(c.pid, nullptr, 0);
      stop_failures_.push_back(c.spec.name + " did not stop within " +
                               std::to_string(grace.count()) + " ms and was killed");
      c.pid = -1;
    }
  }
}

bool Supervisor::any_failed() const {
  return std::any_of(children_.begin(), children_.end(), [](const Child& c) { return c.failed; });
}

std::vector<std::string> Supervisor::Failures() const {
  std::vector<std::string> out;
  for (const Child& c : children_) {
    if (c.failed) out.push_back(c.failure);
  }
  return out;
}

int Supervisor::restarts() const {
  int n = 0;
  for (const Child& c : children_) n += c.restarts;
  return n;
}

pid_t Supervisor::pid(const std::string& name) const {
  for (const Child& c : children_) {
    if (c.spec.name == name) return c.pid;
  }
  return -1;
}

}  // namespace softarm::train
