// The one file frame of softarm's binary files (learner checkpoints, policy files): a
// fixed header in front of a serialized message, so that truncation, flipped bits and
// foreign files are caught before anything is parsed.
//
// Layout (little-endian; kFrameHeaderBytes = 24):
//   bytes 0..7    magic, 8 bytes ending in "\r\n" (the pair exposes text-mode mangling)
//   bytes 8..11   uint32 format version
//   bytes 12..15  uint32 CRC32 (zlib's polynomial) of every byte from 16 to the end
//   bytes 16..23  uint64 length of the message
//   then the message, then the trailer: whatever follows the message (a checkpoint's
//   raw replay section), which a format without a trailer must not have.
//
// Contract
// - Frame() builds the whole image in memory; no I/O.
// - Unframe() checks, in this order, and refuses with a BadInput whose message starts
//   with the format's name (or "not a framed softarm <name>"):
//     1. too short for the header: "truncated" when the bytes present start like the
//        magic, else foreign (2.);
//     2. foreign magic (the format's hint appended, e.g. what to do about older files);
//     3. unknown version;
//     4. inconsistent length (a message longer than the bytes after the header, or, with
//        no trailer, not exactly those bytes); the message also says whether the CRC32
//        matches, which tells a damaged file from one written inconsistently;
//     5. CRC32 mismatch.
//   On success it returns views into `contents`. No I/O, never throws.
#ifndef SOFTARM_LIBS_UTIL_FRAME_H_
#define SOFTARM_LIBS_UTIL_FRAME_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "libs/util/result.h"

namespace softarm::util {

inline constexpr std::size_t kFrameHeaderBytes = 24;
inline constexpr std::size_t kFrameMagicBytes = 8;

// CRC-32 with zlib's polynomial (crc32_z).
std::uint32_t Crc32(std::string_view data);

struct FrameFormat {
  std::string_view magic;  // kFrameMagicBytes bytes
  std::uint32_t version;   // the one version this build writes and reads
  std::string_view name;   // what the file is, in messages: "checkpoint", "policy file"
  bool has_trailer = false;
  std::string_view foreign_hint;  // appended to the foreign-magic message; may be empty
};

// `append_trailer` must append exactly `trailer_bytes` bytes (it may be empty when 0).
std::string Frame(const FrameFormat& format, std::string_view message,
                  std::size_t trailer_bytes = 0,
                  const std::function<void(std::string*)>& append_trailer = {});

struct Unframed {
  std::string_view message;
  std::string_view trailer;  // empty for a format without one
};
Result<Unframed> Unframe(const FrameFormat& format, std::string_view contents);

}  // namespace softarm::util

#endif  // SOFTARM_LIBS_UTIL_FRAME_H_
