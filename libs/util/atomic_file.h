// Crash-safe file replacement.
//
// Contract: WriteFileAtomically() writes `contents` to a temporary file in the target's
// folder, fsyncs it, renames it over `path` and fsyncs the folder, so that after a crash
// `path` holds either the old or the new contents, never a mix. Blocks on disk I/O.
// Returns false and fills `error` (with the failing step and errno text) on failure,
// leaving any previous file at `path` untouched.
#ifndef SOFTARM_LIBS_UTIL_ATOMIC_FILE_H_
#define SOFTARM_LIBS_UTIL_ATOMIC_FILE_H_

#include <optional>
#include <string>
#include <string_view>

namespace softarm::util {

bool WriteFileAtomically(const std::string& path, std::string_view contents, std::string* error);

// Reads a whole file; nullopt (and `error`) when it cannot be opened or read.
std::optional<std::string> ReadFile(const std::string& path, std::string* error);

}  // namespace softarm::util

#endif  // SOFTARM_LIBS_UTIL_ATOMIC_FILE_H_
