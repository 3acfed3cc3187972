#include "libs/rl/checkpoint.h"

#include <zlib.h>

#include <bit>
#include <cstring>

namespace softarm::rl {
namespace {

static_assert(std::endian::native == std::endian::little, "header fields are native-endian");

constexpr char kMagic[8] = {'S', 'A', 'C', 'K', 'P', 'T', '\r', '\n'};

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

}  // namespace

std::uint32_t Crc32(std::string_view data) {
  uLong crc = crc32_z(0L, Z_NULL, 0);
  crc = crc32_z(crc, reinterpret_cast<const Bytef*>(data.data()), data.size());
  return static_cast<std::uint32_t>(crc);
}

std::string FrameCheckpoint(std::string_view message, std::size_t raw_bytes,
                            const std::function<void(std::string*)>& append_raw,
                            std::uint32_t version) {
  std::string out;
  out.reserve(kCheckpointHeaderBytes + message.size() + raw_bytes);
  out.append(kMagic, sizeof(kMagic));
  Put<std::uint32_t>(&out, version);
  Put<std::uint32_t>(&out, 0);  // CRC, patched below
  Put<std::uint64_t>(&out, message.size());
  out.append(message);
  append_raw(&out);
  const std::uint32_t crc = Crc32(std::string_view(out).substr(16));
  std::memcpy(out.data() + 12, &crc, sizeof(crc));
  return out;
}

bool UnframeCheckpoint(std::string_view contents, std::string_view* message, std::string_view* raw,
                       std::string* error) {
  if (contents.size() < kCheckpointHeaderBytes) {
    *error = "checkpoint is truncated (" + std::to_string(contents.size()) +
             " bytes, shorter than its header)";
    return false;
  }
  if (std::memcmp(contents.data(), kMagic, sizeof(kMagic)) != 0) {
    *error = "not a softarm checkpoint (bad magic)";
    return false;
  }
  const auto version = Get<std::uint32_t>(contents, 8);
  if (version != wire::kCheckpointFormatVersion) {
    *error = "checkpoint format version " + std::to_string(version) +
             " is not known (this build reads " + std::to_string(wire::kCheckpointFormatVersion) +
             ")";
    return false;
  }
  const auto stored_crc = Get<std::uint32_t>(contents, 12);
  const std::uint32_t crc = Crc32(contents.substr(16));
  if (crc != stored_crc) {
    *error = "checkpoint is damaged or truncated (CRC32 mismatch)";
    return false;
  }
  const auto length = Get<std::uint64_t>(contents, 16);
  if (length > contents.size() - kCheckpointHeaderBytes) {
    *error = "checkpoint is truncated (message length " + std::to_string(length) + " exceeds the " +
             std::to_string(contents.size() - kCheckpointHeaderBytes) + " bytes present)";
    return false;
  }
  *message = contents.substr(kCheckpointHeaderBytes, length);
  *raw = contents.substr(kCheckpointHeaderBytes + length);
  return true;
}

}  // namespace softarm::rl
