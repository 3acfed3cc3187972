// The outcome of checking bytes that entered a process, and the closed list of reasons
// to refuse them (the names are metric names: "<prefix>.<topic>.rejected.<reason>").
//
// Contract: value types and a pure name function; nothing blocks, nothing throws
// (except std::bad_alloc). kUnparsable through kOutOfBounds are decided by libs/wire
// (Decode() and the validators); kOversized, kDuplicate, kWrongKind and kCallbackError
// by libs/transport's subscriber around them. The numeric order is part of the metrics
// layout: append new reasons at the end. ToStatus() is the same outcome in the one error
// model (docs/architecture.md "Errors"), for callers that pass a refusal up as a value.
#ifndef SOFTARM_LIBS_WIRE_VERDICT_H_
#define SOFTARM_LIBS_WIRE_VERDICT_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>

#include "libs/util/result.h"

namespace softarm::wire {

enum class RejectReason : std::uint8_t {
  kOversized = 0,     // payload above the topic's ceiling (checked before parsing)
  kUnparsable,        // protobuf parse failed
  kBadSchemaVersion,  // schema_version (or Network.format_version) unknown
  kBadShape,          // array sizes, dims, layer shapes or required ids inconsistent
  kNonFinite,         // NaN or infinity in a float/double field
  kOutOfBounds,       // action outside [-1, 1], reward outside limits, flag not 0/1, ...
  kDuplicate,         // envelope seq not above the sender's last (duplicate/reordered)
  kWrongKind,         // envelope kind is not the topic's message type
  kCallbackError,     // the user callback threw (counted, process keeps running)
};
inline constexpr std::size_t kRejectReasonCount = 9;

// "oversized", "unparsable", "bad_schema_version", "bad_shape", "non_finite",
// "out_of_bounds", "duplicate", "wrong_kind", "callback_error".
std::string_view RejectReasonName(RejectReason reason);

struct Verdict {
  bool ok = true;
  RejectReason reason = RejectReason::kBadShape;
  std::string detail;  // empty when ok; otherwise names the field and the bad value

  static Verdict Ok() { return {}; }
  static Verdict Reject(RejectReason reason, std::string detail) {
    return {false, reason, std::move(detail)};
  }

  // OK when ok; otherwise a BadInput whose message is the detail (what a peer or a file
  // sent is the caller's input). The reason stays here, for the reject counters.
  util::Status ToStatus() const {
    if (ok) return util::OkStatus();
    return util::BadInput(detail);
  }
};

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_VERDICT_H_
