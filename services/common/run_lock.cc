#include "services/common/run_lock.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/vfs.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <sstream>

#include "services/common/process_identity.h"
#include "services/common/run_config.h"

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

// "alive=" and 20 digits: the heartbeat rewrites the digits in place, so a reader never
// sees a half-written record.
constexpr int kAliveDigits = 20;

long long NowSeconds() { return static_cast<long long>(std::time(nullptr)); }

// Why the record's holder must be taken as alive although its lock is free here, or ""
// if it need not be. Only a record that was not released and whose heartbeat is younger
// than kStaleAfter (or from the future: two hosts' clocks differ) counts; then a holder
// on another host is alive there, and one on this host is alive if its pid is (it
// reached the folder by another path whose locks are separate, e.g. a FUSE view).
std::string LiveHolder(const std::string& record, const proto::ProcessIdentity& me) {
  const std::string host = Field(record, "host");
  const std::string alive = Field(record, "alive");
  if (host.empty() || alive.empty()) return "";  // no record, or one from before heartbeats
  long long when = 0;
  if (std::sscanf(alive.c_str(), "%lld", &when) != 1 || when == 0) return "";  // released
  const long long age = NowSeconds() - when;
  if (age >= RunLock::kStaleAfter.count()) return "";
  const std::string beat =
      "its heartbeat is " + std::to_string(age < 0 ? 0 : age) + " s old and it was never released";
  if (host != me.host()) return "written by a holder on host " + host + "; " + beat;
  long long pid = 0;
  if (std::sscanf(Field(record, "pid").c_str(), "%lld", &pid) != 1 || pid <= 0 ||
      pid == static_cast<long long>(me.pid())) {
    return "";
  }
  const bool running = ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
  if (!running) return "";  // it died on this host: the kernel released its lock
  return "written by pid " + std::to_string(pid) + " of this host, which is running; " + beat;
}

}  // namespace

std::optional<std::string> NetworkFilesystemName(long f_type) {
  // linux/magic.h and statfs(2); compared as 32 bits (f_type is a signed word).
  switch (static_cast<std::uint32_t>(static_cast<unsigned long>(f_type) & 0xFFFFFFFFu)) {
    case 0x6969u:
      return "nfs";
    case 0x517Bu:
      return "smb";
    case 0xFF534D42u:
      return "cifs";
    case 0xFE534D42u:
      return "smb2";
    case 0x65735546u:
      return "fuse (sshfs, s3fs, glusterfs, virtiofs, ...)";
    case 0x00C36400u:
      return "ceph";
    case 0x01021997u:
      return "9p";
    case 0x5346414Fu:
    case 0x6B414653u:
      return "afs";
    case 0x73757245u:
      return "coda";
    case 0x01161970u:
      return "gfs2";
    case 0x7461636Fu:
      return "ocfs2";
    case 0x0BD00BD0u:
      return "lustre";
    case 0x564Cu:
      return "ncpfs";
    case 0x20030528u:
      return "orangefs";
    default:
      return std::nullopt;
  }
}

std::optional<std::string> NetworkFilesystem(const std::string& path) {
  std::filesystem::path p = std::filesystem::absolute(path);
  std::error_code ec;
  // The run root may not exist yet: its nearest existing ancestor decides.
  while (!std::filesystem::exists(p, ec) && p.has_parent_path() && p != p.parent_path()) {
    p = p.parent_path();
  }
  struct statfs fs {};
  if (::statfs(p.c_str(), &fs) != 0) return std::nullopt;  // cannot tell; Acquire decides
  return NetworkFilesystemName(static_cast<long>(fs.f_type));
}

void CheckLocalRunRoot(const RunConfig& config) {
  if (config.allow_network_root) return;
  if (std::optional<std::string> fs = NetworkFilesystem(config.run_root)) {
    throw ConfigError("run.root: '" + config.run_root + "' is on a " + *fs +
                      " filesystem; the runs folder belongs to the learner's and evaluator's "
                      "host, and a folder shared by two hosts lets two learners write one run "
                      "when its locks do not reach across hosts (docs/operations.md \"Several "
                      "hosts\"). Use a local folder, or set run.allow_network_root true if "
                      "only this host uses it");
  }
}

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
  const std::string old_record = ReadRecord(fd);
  if (const std::string why = LiveHolder(old_record, holder); !why.empty()) {
    ::close(fd);
    *error = "the run's " + role + " may be running elsewhere: " + path +
             " is free here, but its record (" + OneLine(old_record) + ") was " + why +
             ". The runs folder seems shared by two hosts (or reached by two paths) whose "
             "locks do not reach each other; give the learner's and evaluator's host its "
             "own local run.root (docs/operations.md \"Several hosts\"). If that process "
             "has stopped, this start succeeds once its heartbeat is " +
             std::to_string(kStaleAfter.count()) + " s old";
    return std::nullopt;
  }
  std::string previous = Field(old_record, "incarnation");
  std::ostringstream record;
  record << "role=" << role << "\nname=" << holder.name() << "\nhost=" << holder.host()
         << "\npid=" << holder.pid() << "\nincarnation=" << holder.incarnation()
         << "\nstarted=" << Describe(holder) << "\nalive=";
  const long alive_offset = static_cast<long>(record.str().size());
  char digits[kAliveDigits + 2];
  std::snprintf(digits, sizeof(digits), "%0*lld\n", kAliveDigits, NowSeconds());
  record << digits;
  const std::string text = record.str();
  // The record is informative; a failure to write it (full disk) does not lose the lock.
  if (::ftruncate(fd, 0) == 0) {
    [[maybe_unused]] const ssize_t n = ::pwrite(fd, text.data(), text.size(), 0);
  }
  return RunLock(fd, path, std::move(previous), alive_offset);
}

RunLock::RunLock(int fd, std::string path, std::string previous, long alive_offset)
    : fd_(fd),
      path_(std::move(path)),
      previous_incarnation_(std::move(previous)),
      heartbeat_(std::make_unique<Heartbeat>(fd, alive_offset)) {}

RunLock::Heartbeat::Heartbeat(int fd, long offset) : fd_(fd), offset_(offset) {
  thread_ = std::thread([this] {
    std::unique_lock lock(mu_);
    while (!cv_.wait_for(lock, kHeartbeatPeriod, [this] { return stop_; })) {
      Write(NowSeconds());
    }
  });
}

RunLock::Heartbeat::~Heartbeat() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
  Write(0);  // released: a successor on another host need not wait out the heartbeat
}

void RunLock::Heartbeat::Write(long long value) const {
  char digits[kAliveDigits + 1];
  std::snprintf(digits, sizeof(digits), "%0*lld", kAliveDigits, value);
  [[maybe_unused]] const ssize_t n = ::pwrite(fd_, digits, kAliveDigits, offset_);
}

void RunLock::Release() {
  heartbeat_.reset();          // before the fd closes: it writes through it
  if (fd_ >= 0) ::close(fd_);  // releases the flock
  fd_ = -1;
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
      previous_incarnation_(std::move(other.previous_incarnation_)),
      heartbeat_(std::move(other.heartbeat_)) {
  other.fd_ = -1;
}

RunLock& RunLock::operator=(RunLock&& other) noexcept {
  if (this != &other) {
    Release();
    fd_ = other.fd_;
    path_ = std::move(other.path_);
    previous_incarnation_ = std::move(other.previous_incarnation_);
    heartbeat_ = std::move(other.heartbeat_);
    other.fd_ = -1;
  }
  return *this;
}

RunLock::~RunLock() { Release(); }

}  // namespace softarm::services
