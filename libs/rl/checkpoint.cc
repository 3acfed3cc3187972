#include "libs/rl/checkpoint.h"

namespace softarm::rl {
namespace {

constexpr util::FrameFormat kCheckpointFrame{.magic = std::string_view("SACKPT\r\n", 8),
                                             .version = wire::kCheckpointFormatVersion,
                                             .name = "checkpoint",
                                             .has_trailer = true};

}  // namespace

std::string FrameCheckpoint(std::string_view message, std::size_t raw_bytes,
                            const std::function<void(std::string*)>& append_raw,
                            std::uint32_t version) {
  util::FrameFormat format = kCheckpointFrame;
  format.version = version;
  return util::Frame(format, message, raw_bytes, append_raw);
}

util::Result<util::Unframed> UnframeCheckpoint(std::string_view contents) {
  return util::Unframe(kCheckpointFrame, contents);
}

}  // namespace softarm::rl
