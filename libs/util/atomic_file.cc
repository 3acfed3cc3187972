#include "libs/util/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace softarm::util {
namespace {

bool Fail(std::string* error, const std::string& what) {
  if (error != nullptr) *error = what + ": " + std::strerror(errno);
  return false;
}

}  // namespace

bool WriteFileAtomically(const std::string& path, std::string_view contents, std::string* error) {
  std::filesystem::path target(path);
  std::filesystem::path dir = target.parent_path();
  if (dir.empty()) dir = ".";
  // Built by appends: GCC 12 raises a false -Wrestrict on "." + std::string&&.
  std::string name = ".";
  name.append(target.filename().string()).append(".tmp.XXXXXX");
  std::string tmpl = (dir / name).string();
  int fd = ::mkstemp(tmpl.data());
  if (fd < 0) return Fail(error, "create temporary file in " + dir.string());
  // mkstemp creates 0600; the files we write (policies, plots, checkpoints) are meant to
  // be read by the user's other tools.
  ::fchmod(fd, 0644);
  const char* data = contents.data();
  size_t left = contents.size();
  while (left > 0) {
    ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      Fail(error, "write " + tmpl);
      ::close(fd);
      ::unlink(tmpl.c_str());
      return false;
    }
    data += n;
    left -= static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    Fail(error, "fsync " + tmpl);
    ::close(fd);
    ::unlink(tmpl.c_str());
    return false;
  }
  ::close(fd);
  if (::rename(tmpl.c_str(), path.c_str()) != 0) {
    Fail(error, "rename " + tmpl + " to " + path);
    ::unlink(tmpl.c_str());
    return false;
  }
  int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd < 0) return Fail(error, "open folder " + dir.string());
  const bool synced = ::fsync(dir_fd) == 0;
  ::close(dir_fd);
  if (!synced) return Fail(error, "fsync folder " + dir.string());
  return true;
}

std::optional<std::string> ReadFile(const std::string& path, std::string* error,
                                    std::uint64_t max_bytes) {
  auto fail = [&](const std::string& what) -> std::optional<std::string> {
    if (error != nullptr) *error = what;
    return std::nullopt;
  };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return fail("cannot open " + path + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return fail(path + " is not a regular file");
  }
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    ::close(fd);
    return fail(path + " is " + std::to_string(st.st_size) + " bytes, more than the " +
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
      return fail("cannot read " + path + ": " + reason);
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (got > max_bytes) return fail(path + " grew past " + std::to_string(max_bytes) + " bytes");
  out.resize(got);
  return out;
}

}  // namespace softarm::util
