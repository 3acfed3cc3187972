#include "libs/util/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace softarm::util {
namespace {

Error Fail(const std::string& what) { return IoError(what + ": " + std::strerror(errno)); }

}  // namespace

Status WriteFileAtomically(const std::string& path, std::string_view contents) {
  std::filesystem::path target(path);
  std::filesystem::path dir = target.parent_path();
  if (dir.empty()) dir = ".";
  // Built by appends: GCC 12 raises a false -Wrestrict on "." + std::string&&.
  std::string name = ".";
  name.append(target.filename().string()).append(".tmp.XXXXXX");
  std::string tmpl = (dir / name).string();
  int fd = ::mkstemp(tmpl.data());
  if (fd < 0) return Fail("create temporary file in " + dir.string());
  // mkstemp creates 0600; the files we write (policies, plots, checkpoints) are meant to
  // be read by the user's other tools.
  ::fchmod(fd, 0644);
  const char* data = contents.data();
  size_t left = contents.size();
  while (left > 0) {
    ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      Error error = Fail("write " + tmpl);
      ::close(fd);
      ::unlink(tmpl.c_str());
      return error;
    }
    data += n;
    left -= static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    Error error = Fail("fsync " + tmpl);
    ::close(fd);
    ::unlink(tmpl.c_str());
    return error;
  }
  ::close(fd);
  if (::rename(tmpl.c_str(), path.c_str()) != 0) {
    Error error = Fail("rename " + tmpl + " to " + path);
    ::unlink(tmpl.c_str());
    return error;
  }
  int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd < 0) return Fail("open folder " + dir.string());
  const bool synced = ::fsync(dir_fd) == 0;
  ::close(dir_fd);
  if (!synced) return Fail("fsync folder " + dir.string());
  return OkStatus();
}

Result<std::string> ReadFile(const std::string& path, std::uint64_t max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int open_errno = errno;
    std::string what = "cannot open " + path + ": " + std::strerror(open_errno);
    return open_errno == ENOENT ? NotFound(std::move(what)) : IoError(std::move(what));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return BadInput(path + " is not a regular file");
  }
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    ::close(fd);
    return BadInput(path + " is " + std::to_string(st.st_size) + " bytes, more than the " +
                    std::to_string(max_bytes) + " this reader accepts");
  }
  std::string out;
  out.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  // Reads up to one byte past the size: a file that grew meanwhile is refused, not cut.
  while (true) {
    if (got == out.size()) {
      if (out.size() > max_bytes) break;
      out.resize(out.size() + 1);
    }
    const ssize_t n = ::read(fd, out.data() + got, out.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string reason = std::strerror(errno);
      ::close(fd);
      return IoError("cannot read " + path + ": " + reason);
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (got > max_bytes) return BadInput(path + " grew past " + std::to_string(max_bytes) + " bytes");
  out.resize(got);
  return out;
}

}  // namespace softarm::util
