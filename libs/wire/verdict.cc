#include "libs/wire/verdict.h"

namespace softarm::wire {

std::string_view RejectReasonName(RejectReason reason) {
  switch (reason) {
    case RejectReason::kOversized:
      return "oversized";
    case RejectReason::kUnparsable:
      return "unparsable";
    case RejectReason::kBadSchemaVersion:
      return "bad_schema_version";
    case RejectReason::kBadShape:
      return "bad_shape";
    case RejectReason::kNonFinite:
      return "non_finite";
    case RejectReason::kOutOfBounds:
      return "out_of_bounds";
    case RejectReason::kDuplicate:
      return "duplicate";
    case RejectReason::kWrongKind:
      return "wrong_kind";
    case RejectReason::kCallbackError:
      return "callback_error";
  }
  return "unknown";
}

}  // namespace softarm::wire
