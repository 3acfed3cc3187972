// Framing of checkpoint files: one serialized proto::Checkpoint plus a raw section, in
// the project's one file frame (libs/util/frame.h) with the magic "SACKPT\r\n" and
// version wire::kCheckpointFormatVersion:
//   bytes 0..7    magic "SACKPT\r\n"
//   bytes 8..11   uint32 file format version (wire::kCheckpointFormatVersion)
//   bytes 12..15  uint32 CRC32 (zlib polynomial) of every byte from 16 to the end
//   bytes 16..23  uint64 length of the serialized proto::Checkpoint
//   then the message, then the raw section (the frame's trailer).
// Contract: FrameCheckpoint() builds the whole file image in memory (the caller writes
// it with util::WriteFileAtomically). UnframeCheckpoint() refuses, with a BadInput, what
// util::Unframe() refuses (too short, foreign magic, unknown version, inconsistent
// length, CRC mismatch, in that order), so truncation and flipped bits are caught
// before parsing; on success it returns views into `contents`. No I/O here.
#ifndef SOFTARM_LIBS_RL_CHECKPOINT_H_
#define SOFTARM_LIBS_RL_CHECKPOINT_H_

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "libs/util/frame.h"
#include "libs/util/result.h"
#include "libs/wire/limits.h"

namespace softarm::rl {

inline constexpr std::size_t kCheckpointHeaderBytes = util::kFrameHeaderBytes;

// `append_raw` must append exactly raw_bytes bytes.
std::string FrameCheckpoint(std::string_view message, std::size_t raw_bytes,
                            const std::function<void(std::string*)>& append_raw,
                            std::uint32_t version = wire::kCheckpointFormatVersion);
// The message and the raw section (the trailer).
util::Result<util::Unframed> UnframeCheckpoint(std::string_view contents);

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_CHECKPOINT_H_
