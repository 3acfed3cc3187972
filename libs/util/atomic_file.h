// Crash-safe file replacement.
//
// Contract: WriteFileAtomically() writes `contents` to a temporary file in the target's
// folder, fsyncs it, renames it over `path` and fsyncs the folder, so that after a crash
// `path` holds either the old or the new contents, never a mix. Blocks on disk I/O.
// Returns false and fills `error` (with the failing step and errno text) on failure,
// leaving any previous file at `path` untouched.
#ifndef SOFTARM_LIBS_UTIL_ATOMIC_FILE_H_
#define SOFTARM_LIBS_UTIL_ATOMIC_FILE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace softarm::util {

bool WriteFileAtomically(const std::string& path, std::string_view contents, std::string* error);

// Reads a whole regular file of at most `max_bytes` bytes; nullopt (and `error`) when it
// cannot be opened or read, is not a regular file (a folder, /dev/zero, a FIFO) or is
// larger, so that no input makes a reader allocate without bound.
inline constexpr std::uint64_t kDefaultMaxReadBytes = std::uint64_t{1} << 30;  // 1 GiB
std::optional<std::string> ReadFile(const std::string& path, std::string* error,
                                    std::uint64_t max_bytes = kDefaultMaxReadBytes);

}  // namespace softarm::util

#endif  // SOFTARM_LIBS_UTIL_ATOMIC_FILE_H_
