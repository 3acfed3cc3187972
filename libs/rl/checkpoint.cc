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

bool UnframeCheckpoint(std::string_view contents, std::string_view* message, std::string_view* raw,
                       std::string* error) {
  const util::Result<util::Unframed> unframed = util::Unframe(kCheckpointFrame, contents);
  if (!unframed.ok()) {
    *error = unframed.error().message();
    return false;
  }
  *message = unframed->message;
  *raw = unframed->trailer;
  return true;
}

}  // namespace softarm::rl
