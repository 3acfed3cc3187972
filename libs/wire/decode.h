// The boundary check of every DDS message: bytes in, a parsed and validated message
// out. libs/transport's Subscriber calls Decode() once per received payload, so code
// behind a subscriber never validates again.
//
// Contract: Validate() dispatches to the message family's validator (transitions.h,
// weights.h, metrics.h, reports.h, policy.h, rig.h). Decode() parses `bytes` into *msg
// (kUnparsable when protobuf refuses them) and returns Validate(); on a reject *msg is
// in an unspecified but valid state. Pure, never blocks, never throws (except
// std::bad_alloc). The payload-size ceiling is the topic's (transport QoS) and is checked
// by the caller before parsing.
#ifndef SOFTARM_LIBS_WIRE_DECODE_H_
#define SOFTARM_LIBS_WIRE_DECODE_H_

#include <cstdint>
#include <span>

#include "libs/wire/limits.h"
#include "libs/wire/metrics.h"
#include "libs/wire/policy.h"
#include "libs/wire/reports.h"
#include "libs/wire/rig.h"
#include "libs/wire/transitions.h"
#include "libs/wire/verdict.h"
#include "libs/wire/weights.h"

namespace softarm::wire {

inline Verdict Validate(const proto::TransitionBatch& m, const Limits& l) {
  return ValidateTransitionBatch(m, l);
}
inline Verdict Validate(const proto::ActorWeights& m, const Limits& l) {
  return ValidateActorWeights(m, l);
}
inline Verdict Validate(const proto::Metrics& m, const Limits& l) { return ValidateMetrics(m, l); }
inline Verdict Validate(const proto::EvaluationReport& m, const Limits& l) {
  return ValidateEvaluationReport(m, l);
}
inline Verdict Validate(const proto::PolicyRequest& m, const Limits& l) {
  return ValidatePolicyRequest(m, l);
}
inline Verdict Validate(const proto::PolicyReply& m, const Limits& l) {
  return ValidatePolicyReply(m, l);
}
inline Verdict Validate(const proto::RigCommand& m, const Limits& l) {
  return ValidateRigCommand(m, l);
}
inline Verdict Validate(const proto::RigControl& m, const Limits& l) {
  return ValidateRigControl(m, l);
}
inline Verdict Validate(const proto::RigState& m, const Limits& l) {
  return ValidateRigState(m, l);
}

template <class Msg>
Verdict Decode(std::span<const std::uint8_t> bytes, const Limits& limits, Msg* msg) {
  if (!msg->ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return Verdict::Reject(RejectReason::kUnparsable, "protobuf parse failed");
  }
  return Validate(*msg, limits);
}

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_DECODE_H_
