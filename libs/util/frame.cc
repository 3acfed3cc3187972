#include "libs/util/frame.h"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cassert>
#include <cstring>

namespace softarm::util {
namespace {

static_assert(std::endian::native == std::endian::little, "header fields are native-endian");

constexpr std::size_t kVersionAt = 8, kCrcAt = 12, kLengthAt = 16;

template <typename T>
void Put(std::string* out, T value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}
template <typename T>
T Get(std::string_view data, std::size_t offset) {
  T value;
  std::memcpy(&value, data.data() + offset, sizeof(T));
  return value;
}

// The magic as text, without its "\r\n".
std::string_view MagicText(std::string_view magic) { return magic.substr(0, magic.size() - 2); }

std::string Foreign(const FrameFormat& f) {
  std::string out = "not a framed softarm " + std::string(f.name) +
                    " (it does not start with the " + std::string(MagicText(f.magic)) + " magic";
  if (!f.foreign_hint.empty()) out += "; " + std::string(f.foreign_hint);
  return out + ")";
}

}  // namespace

std::uint32_t Crc32(std::string_view data) {
  uLong crc = crc32_z(0L, Z_NULL, 0);
  crc = crc32_z(crc, reinterpret_cast<const Bytef*>(data.data()), data.size());
  return static_cast<std::uint32_t>(crc);
}

std::string Frame(const FrameFormat& format, std::string_view message, std::size_t trailer_bytes,
                  const std::function<void(std::string*)>& append_trailer) {
  assert(format.magic.size() == kFrameMagicBytes);
  std::string out;
  out.reserve(kFrameHeaderBytes + message.size() + trailer_bytes);
  out.append(format.magic);
  Put<std::uint32_t>(&out, format.version);
  Put<std::uint32_t>(&out, 0);  // CRC, patched below
  Put<std::uint64_t>(&out, message.size());
  out.append(message);
  if (append_trailer) append_trailer(&out);
  const std::uint32_t crc = Crc32(std::string_view(out).substr(kLengthAt));
  std::memcpy(out.data() + kCrcAt, &crc, sizeof(crc));
  return out;
}

Result<Unframed> Unframe(const FrameFormat& format, std::string_view contents) {
  const std::string name(format.name);
  if (contents.size() < kFrameHeaderBytes) {
    // A piece of one of ours is truncated; anything else was never one of ours.
    const std::size_t n = std::min(contents.size(), format.magic.size());
    if (contents.substr(0, n) != format.magic.substr(0, n)) return BadInput(Foreign(format));
    return BadInput(name + " is truncated (" + std::to_string(contents.size()) +
                    " bytes, shorter than its " + std::to_string(kFrameHeaderBytes) +
                    "-byte header)");
  }
  if (contents.substr(0, format.magic.size()) != format.magic) return BadInput(Foreign(format));
  const auto version = Get<std::uint32_t>(contents, kVersionAt);
  if (version != format.version) {
    return BadInput(name + " version " + std::to_string(version) +
                    " is not known (this build reads " + std::to_string(format.version) + ")");
  }
  const auto stored_crc = Get<std::uint32_t>(contents, kCrcAt);
  const auto length = Get<std::uint64_t>(contents, kLengthAt);
  const std::size_t present = contents.size() - kFrameHeaderBytes;
  if (length > present || (!format.has_trailer && length != present)) {
    const bool crc_matches = Crc32(contents.substr(kLengthAt)) == stored_crc;
    return BadInput(name + (crc_matches ? " is inconsistent" : " is truncated or damaged") +
                    " (its header announces a message of " + std::to_string(length) + " bytes, " +
                    std::to_string(present) + " bytes follow the header" +
                    (crc_matches ? ", though its CRC32 matches)" : "; CRC32 mismatch)"));
  }
  if (Crc32(contents.substr(kLengthAt)) != stored_crc) {
    return BadInput(name + (format.has_trailer ? " is damaged or truncated" : " is damaged") +
                    " (CRC32 mismatch)");
  }
  return Unframed{.message = contents.substr(kFrameHeaderBytes, length),
                  .trailer = contents.substr(kFrameHeaderBytes + length)};
}

}  // namespace softarm::util
