#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <thread>

#include "libs/rig/driver.h"

extern char** environ;

namespace softarm::rig {
namespace {

std::string Errno(const char* what) { return std::string(what) + ": " + ::strerror(errno); }

void CloseFd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

}  // namespace

ProcessDriver::ProcessDriver(std::string command_line) : command_line_(std::move(command_line)) {}

ProcessDriver::~ProcessDriver() { Stop(); }

util::Status ProcessDriver::Start() {
  if (pid_ > 0) return util::Internal("driver already started");
  // A driver that dies makes our next write fail with EPIPE instead of killing the rig.
  struct sigaction current {};
  if (::sigaction(SIGPIPE, nullptr, &current) == 0 && current.sa_handler == SIG_DFL) {
    ::signal(SIGPIPE, SIG_IGN);
  }
  int in[2], out[2];
  // Close-on-exec on every end: only this rig holds the write end of the driver's stdin.
  if (::pipe2(in, O_CLOEXEC) != 0) return util::IoError(Errno("pipe"));
  if (::pipe2(out, O_CLOEXEC) != 0) {
    ::close(in[0]);
    ::close(in[1]);
    return util::IoError(Errno("pipe"));
  }
  // Built before fork: the child may only make async-signal-safe calls (the rig has
  // threads), and execve is one, execl is not.
  const char* argv[] = {"sh", "-c", command_line_.c_str(), nullptr};
  const pid_t pid = ::fork();
  if (pid < 0) {
    for (int fd : {in[0], in[1], out[0], out[1]}) ::close(fd);
    return util::IoError(Errno("fork"));
  }
  if (pid == 0) {
    // The child: only async-signal-safe calls until exec.
    ::setpgid(0, 0);
    ::dup2(in[0], STDIN_FILENO);  // dup2 clears close-on-exec on the copy
    ::dup2(out[1], STDOUT_FILENO);
    ::execve("/bin/sh", const_cast<char* const*>(argv), environ);
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also from the parent: no race with Stop()'s kill of the group
  ::close(in[0]);
  ::close(out[1]);
  pid_ = pid;
  to_driver_ = in[1];
  from_driver_ = out[0];
  // Writes never block the loop: a driver that stops reading is a stall.
  ::fcntl(to_driver_, F_SETFL, ::fcntl(to_driver_, F_GETFL) | O_NONBLOCK);
  return util::OkStatus();
}

bool ProcessDriver::Reap(bool block) {
  if (reaped_) return true;
  if (pid_ <= 0) return false;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, block ? 0 : WNOHANG);
  if (r == pid_) {
    reaped_ = true;
    exit_status_ = status;
    return true;
  }
  return false;
}

util::Error ProcessDriver::Exited() {
  // The pipe closed: the driver exits now or soon; give it 200 ms to be reaped.
  for (int i = 0; i < 40 && !Reap(false); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!reaped_) return util::IoError("driver closed its stdout");
  if (WIFEXITED(exit_status_)) {
    return util::IoError("driver exited with status " + std::to_string(WEXITSTATUS(exit_status_)));
  }
  if (WIFSIGNALED(exit_status_)) {
    return util::IoError("driver killed by signal " + std::to_string(WTERMSIG(exit_status_)));
  }
  return util::IoError("driver ended");
}

util::Status ProcessDriver::Send(std::uint64_t seq, const Commands& commands_mm) {
  if (to_driver_ < 0) return util::IoError("driver not running");
  const std::string line = FormatCommand(seq, commands_mm);
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(to_driver_, line.data() + done, line.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && errno == EAGAIN) {
      return util::Unavailable("driver does not read its stdin (pipe full)");
    } else if (n < 0 && errno == EPIPE) {
      return Exited();
    } else {
      return util::IoError(Errno("write to driver"));
    }
  }
  return util::OkStatus();
}

util::Result<DriverReply> ProcessDriver::Receive(std::uint64_t seq, Clock::time_point deadline) {
  if (from_driver_ < 0) return util::IoError("driver not running");
  while (true) {
    // Whole lines already read first.
    for (std::size_t nl; (nl = buffer_.find('\n')) != std::string::npos;) {
      const std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      util::Result<DriverReply> reply = ParseDriverLine(line);
      if (!reply.ok()) return std::move(reply).error().WithContext("driver wrote garbage");
      if (util::Status s = CheckSeq(*reply, seq); !s.ok()) {
        return std::move(s).error().WithContext("driver wrote garbage");
      }
      if (SeqOf(*reply) < seq) {
        ++late_replies_;  // the answer to a step already counted stale
        continue;
      }
      return reply;
    }
    if (buffer_.size() > kMaxDriverLineBytes) {
      return util::BadInput("driver wrote garbage: a line over " +
                            std::to_string(kMaxDriverLineBytes) + " bytes");
    }
    const auto now = Clock::now();
    if (now >= deadline) {
      return util::Unavailable("no reply to SEQ " + std::to_string(seq) + " in time");
    }
    const auto wait = std::chrono::ceil<std::chrono::milliseconds>(deadline - now);
    pollfd p{from_driver_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(wait.count()));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return util::IoError(Errno("poll on driver"));
    if (r == 0) continue;  // the deadline check above ends it
    char chunk[1024];
    const ssize_t n = ::read(from_driver_, chunk, sizeof(chunk));
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n < 0) return util::IoError(Errno("read from driver"));
    if (n == 0) return Exited();
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
}

void ProcessDriver::Stop() {
  if (pid_ <= 0) return;
  CloseFd(to_driver_);  // EOF on its stdin: a polite driver exits
  for (int i = 0; i < 40 && !Reap(false); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!reaped_) {
    ::kill(-pid_, SIGKILL);
    Reap(true);
  } else {
    ::kill(-pid_, SIGKILL);  // whatever the shell left behind in its group
  }
  CloseFd(from_driver_);
  pid_ = -1;
}

}  // namespace softarm::rig
