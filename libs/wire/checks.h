// Building blocks of the validators of libs/wire (not for use outside libs/wire): one
// wording for each kind of refusal, whichever message it is found in.
#ifndef SOFTARM_LIBS_WIRE_CHECKS_H_
#define SOFTARM_LIBS_WIRE_CHECKS_H_

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "libs/wire/limits.h"
#include "libs/wire/verdict.h"
#include "proto/identity.pb.h"

namespace softarm::wire::internal {

template <class Values>
bool AllFinite(const Values& values) {
  for (auto v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

inline std::string SizeDetail(std::string_view field, std::size_t got, std::size_t want) {
  return std::string(field) + " has " + std::to_string(got) + " values, expected " +
         std::to_string(want);
}

inline Verdict CheckSchema(std::uint32_t version) {
  if (version != kSchemaVersion) {
    return Verdict::Reject(RejectReason::kBadSchemaVersion,
                           "schema_version " + std::to_string(version) + ", expected " +
                               std::to_string(kSchemaVersion));
  }
  return Verdict::Ok();
}

// A sender identity is optional (older senders have none); when present its texts are
// bounded.
inline Verdict CheckIdentity(const proto::ProcessIdentity& id, const Limits& limits) {
  for (const std::string* text : {&id.role(), &id.name(), &id.host(), &id.incarnation()}) {
    if (text->size() > limits.max_identity_field_bytes) {
      return Verdict::Reject(RejectReason::kBadShape,
                             "sender identity field of " + std::to_string(text->size()) +
                                 " bytes (at most " +
                                 std::to_string(limits.max_identity_field_bytes) + ")");
    }
  }
  return Verdict::Ok();
}

}  // namespace softarm::wire::internal

#endif  // SOFTARM_LIBS_WIRE_CHECKS_H_
