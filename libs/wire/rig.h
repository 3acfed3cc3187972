// The arm in the loop (proto/rig.proto): what a RigCommand, a RigControl and a RigState
// must look like.
//
// Contract: pure functions, never throw (except std::bad_alloc). All need the schema
// version and a bounded sender identity with an incarnation (the rig serves and
// acknowledges per incarnation). A command carries exactly kRigChambers finite values
// within +-kMaxGeometryMm (whether they are safe is the rig's envelope's business, not
// the wire's); a control an action and a reason of at most max_identity_field_bytes; a
// state kRigChambers applied values, a tip of 3 or 0 values, lengths of 6 or 0, all
// finite, and a known status.
#ifndef SOFTARM_LIBS_WIRE_RIG_H_
#define SOFTARM_LIBS_WIRE_RIG_H_

#include <cstddef>

#include "libs/wire/limits.h"
#include "libs/wire/verdict.h"
#include "proto/rig.pb.h"

namespace softarm::wire {

inline constexpr std::size_t kRigChambers = 6;

Verdict ValidateRigCommand(const proto::RigCommand& command, const Limits& limits);
Verdict ValidateRigControl(const proto::RigControl& control, const Limits& limits);
Verdict ValidateRigState(const proto::RigState& state, const Limits& limits);

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_RIG_H_
