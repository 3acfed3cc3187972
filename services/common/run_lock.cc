#include "services/common/run_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "services/common/process_identity.h"

namespace softarm::services {
namespace {

constexpr std::size_t kMaxRecordBytes = 4096;

std::string LockPath(const std::string& run_dir, const std::string& role) {
  return (std::filesystem::path(run_dir) / (role + ".lock")).string();
}

std::string ReadRecord(int fd) {
  std::string text(kMaxRecordBytes, '\0');
  const ssize_t n = ::pread(fd, text.data(), text.size(), 0);
  text.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  return text;
}

std::string Field(const std::string& record, const std::string& key) {
  std::istringstream in(record);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + "=", 0) == 0) return line.substr(key.size() + 1);
  }
  return "";
}

std::string OneLine(const std::string& record) {
  std::string out;
  std::istringstream in(record);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    out += (out.empty() ? "" : ", ") + line;
  }
  return out.empty() ? "(no record)" : out;
}

}  // namespace

std::optional<RunLock> RunLock::Acquire(const std::string& run_dir, const std::string& role,
                                        const proto::ProcessIdentity& holder, std::string* error) {
  std::error_code ec;
  std::filesystem::create_directories(run_dir, ec);
  const std::string path = LockPath(run_dir, role);
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    *error = "cannot open " + path + ": " + std::strerror(errno);
    return std::nullopt;
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const std::string record = ReadRecord(fd);
    ::close(fd);
    if (err == EWOULDBLOCK) {
      *error =
          "the run's " + role + " is already running: " + path + " is held by " + OneLine(record);
    } else {
      *error = "cannot lock " + path + ": " + std::strerror(err);
    }
    return std::nullopt;
  }
  std::string previous = Field(ReadRecord(fd), "incarnation");
  std::ostringstream record;
  record << "role=" << role << "\nname=" << holder.name() << "\nhost=" << holder.host()
         << "\npid=" << holder.pid() << "\nincarnation=" << holder.incarnation()
         << "\nstarted=" << Describe(holder) << "\n";
  const std::string text = record.str();
  // The record is informative; a failure to write it (full disk) does not lose the lock.
  if (::ftruncate(fd, 0) == 0) {
    [[maybe_unused]] const ssize_t n = ::pwrite(fd, text.data(), text.size(), 0);
  }
  return RunLock(fd, path, std::move(previous));
}

bool RunLock::Held(const std::string& run_dir, const std::string& role, std::string* holder) {
  const std::string path = LockPath(run_dir, role);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  if (held && holder != nullptr) *holder = OneLine(ReadRecord(fd));
  ::close(fd);
  return held;
}

RunLock::RunLock(RunLock&& other) noexcept
    : fd_(other.fd_),
      path_(std::move(other.path_)),
      previous_incarnation_(std::move(other.previous_incarnation_)) {
  other.fd_ = -1;
}

RunLock& RunLock::operator=(RunLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    path_ = std::move(other.path_);
    previous_incarnation_ = std::move(other.previous_incarnation_);
    other.fd_ = -1;
  }
  return *this;
}

RunLock::~RunLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

}  // namespace softarm::services
