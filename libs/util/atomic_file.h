// Crash-safe file replacement.
//
// Contract: WriteFileAtomically() writes `contents` to a temporary file in the target's
// folder, fsyncs it, renames it over `path` and fsyncs the folder, so that after a crash
// `path` holds either the old or the new contents, never a mix. Blocks on disk I/O.
// Fails with an IoError naming the failing step, the file and errno's text, leaving any
// previous file at `path` untouched. Never throws (except std::bad_alloc).
#ifndef SOFTARM_LIBS_UTIL_ATOMIC_FILE_H_
#define SOFTARM_LIBS_UTIL_ATOMIC_FILE_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "libs/util/result.h"

namespace softarm::util {

Status WriteFileAtomically(const std::string& path, std::string_view contents);

// Reads a whole regular file of at most `max_bytes` bytes. Fails with NotFound when it
// does not exist, IoError when it cannot be opened or read, BadInput when it is not a
// regular file (a folder, /dev/zero, a FIFO) or is larger, so that no input makes a
// reader allocate without bound. Every message names the file.
inline constexpr std::uint64_t kDefaultMaxReadBytes = std::uint64_t{1} << 30;  // 1 GiB
Result<std::string> ReadFile(const std::string& path,
                             std::uint64_t max_bytes = kDefaultMaxReadBytes);

}  // namespace softarm::util

#endif  // SOFTARM_LIBS_UTIL_ATOMIC_FILE_H_
