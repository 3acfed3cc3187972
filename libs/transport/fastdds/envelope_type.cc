#include "libs/transport/fastdds/envelope_type.h"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

#include <cstring>

namespace softarm::transport::fastdds {
namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

// XCDR1 size of an Envelope: 4-byte encapsulation header, then (aligned relative to the
// end of the header) seq (8), kind (4 + chars + NUL, padded to 4), payload (4 + bytes).
std::size_t SerializedSize(const Envelope& e) {
  std::size_t size = 8;                 // seq at offset 0
  size += 4 + e.kind.size() + 1;        // string
  size = (size + 3) & ~std::size_t{3};  // align the sequence length
  size += 4 + e.out.size();             // sequence<octet>
  return 4 + size;                      // encapsulation header
}

}  // namespace

std::uint8_t* Envelope::PrepareIn(std::size_t size) {
  if (size > in_capacity_) {
    // No value-initialization: the bytes are overwritten at once.
    in_.reset(new std::uint8_t[size]);
    in_capacity_ = size;
  }
  in_size_ = size;
  return in_.get();
}

EnvelopeType::EnvelopeType() {
  setName(kEnvelopeTypeName);
  // Initial payload-pool reservation; samples grow it (PREALLOCATED_WITH_REALLOC).
  m_typeSize = 4096;
  m_isGetKeyDefined = false;  // keyless topic
  auto_fill_type_object(false);
  auto_fill_type_information(false);
}

bool EnvelopeType::serialize(void* data, SerializedPayload_t* payload) {
  const auto* e = static_cast<const Envelope*>(data);
  try {
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->max_size);
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN,
                               eprosima::fastcdr::Cdr::DDS_CDR);
    payload->encapsulation =
        cdr.endianness() == eprosima::fastcdr::Cdr::BIG_ENDIANNESS ? CDR_BE : CDR_LE;
    cdr.serialize_encapsulation();
    cdr.serialize(e->seq);
    cdr.serialize(e->kind);
    cdr.serialize(static_cast<std::uint32_t>(e->out.size()));
    if (!e->out.empty()) cdr.serializeArray(e->out.data(), e->out.size());
    payload->length = static_cast<std::uint32_t>(cdr.getSerializedDataLength());
    return true;
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  }
}

bool EnvelopeType::deserialize(SerializedPayload_t* payload, void* data) {
  auto* e = static_cast<Envelope*>(data);
  try {
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->length);
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN,
                               eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();
    payload->encapsulation =
        cdr.endianness() == eprosima::fastcdr::Cdr::BIG_ENDIANNESS ? CDR_BE : CDR_LE;
    cdr.deserialize(e->seq);
    cdr.deserialize(e->kind);
    std::uint32_t length = 0;
    cdr.deserialize(length);
    // Checked against what is really left so a corrupt length cannot drive a huge
    // allocation.
    const std::size_t consumed = cdr.getSerializedDataLength();
    if (consumed > payload->length || length > payload->length - consumed) return false;
    std::uint8_t* dst = e->PrepareIn(length);
    if (length > 0) cdr.deserializeArray(dst, length);
    e->out = {};
    return true;
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  }
}

std::function<std::uint32_t()> EnvelopeType::getSerializedSizeProvider(void* data) {
  return [data] {
    return static_cast<std::uint32_t>(SerializedSize(*static_cast<const Envelope*>(data)));
  };
}

void* EnvelopeType::createData() { return new Envelope(); }

void EnvelopeType::deleteData(void* data) { delete static_cast<Envelope*>(data); }

bool EnvelopeType::getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) {
  return false;
}

}  // namespace softarm::transport::fastdds
