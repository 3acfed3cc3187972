// Fast DDS type support for softarm::wire::Envelope (internal header).
//
// Contract: EnvelopeType serializes Envelope exactly as Cyclone's idlc-generated code
// does for cyclonedds/envelope.idl (XCDR1, @final, keyless), under the same type name
// "softarm::wire::Envelope", so the vendors interoperate. It is hand-written because
// fastddsgen needs a Java toolchain at build time, and the type is three fields; it also
// lets the writer serialize straight from the caller's bytes (one copy of a 2 MB
// payload) and the reader reuse one receive buffer. It registers no TypeObject /
// TypeInformation (Cyclone 0.10 and Fast DDS 2.9 disagree on those). serialize() and
// deserialize() return false on overflow or malformed input, never throw; they are
// called on the writer's thread and on Fast DDS receive threads respectively.
#ifndef SOFTARM_LIBS_TRANSPORT_FASTDDS_ENVELOPE_TYPE_H_
#define SOFTARM_LIBS_TRANSPORT_FASTDDS_ENVELOPE_TYPE_H_

#include <cstddef>
#include <cstdint>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <memory>
#include <span>
#include <string>

namespace softarm::transport::fastdds {

inline constexpr char kEnvelopeTypeName[] = "softarm::wire::Envelope";

// One sample. Outgoing: `out` borrows the caller's payload for the duration of write().
// Incoming: the payload lands in `in_` (grown, never shrunk, not zero-filled).
struct Envelope {
  std::uint64_t seq = 0;
  std::string kind;
  std::span<const std::uint8_t> out;

  std::span<const std::uint8_t> in() const { return {in_.get(), in_size_}; }
  std::uint8_t* PrepareIn(std::size_t size);

 private:
  std::unique_ptr<std::uint8_t[]> in_;
  std::size_t in_size_ = 0;
  std::size_t in_capacity_ = 0;
};

class EnvelopeType final : public eprosima::fastdds::dds::TopicDataType {
 public:
  EnvelopeType();
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override;
};

}  // namespace softarm::transport::fastdds

#endif  // SOFTARM_LIBS_TRANSPORT_FASTDDS_ENVELOPE_TYPE_H_
