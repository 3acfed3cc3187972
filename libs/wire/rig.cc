#include "libs/wire/rig.h"

#include <cmath>
#include <string>

#include "libs/wire/checks.h"

namespace softarm::wire {
namespace {

Verdict CheckSender(const proto::ProcessIdentity& sender, const Limits& limits) {
  if (Verdict v = internal::CheckIdentity(sender, limits); !v.ok) return v;
  if (sender.incarnation().empty()) {
    return Verdict::Reject(RejectReason::kBadShape, "sender without incarnation");
  }
  return Verdict::Ok();
}

template <class Values>
Verdict CheckMillimetres(const char* field, const Values& values, std::size_t want_a,
                         std::size_t want_b) {
  const auto n = static_cast<std::size_t>(values.size());
  if (n != want_a && n != want_b) {
    return Verdict::Reject(RejectReason::kBadShape, internal::SizeDetail(field, n, want_a));
  }
  if (!internal::AllFinite(values)) {
    return Verdict::Reject(RejectReason::kNonFinite, std::string(field) + " is non-finite");
  }
  for (double v : values) {
    if (std::abs(v) > kMaxGeometryMm) {
      return Verdict::Reject(RejectReason::kOutOfBounds, std::string(field) + " value " +
                                                             std::to_string(v) + " mm beyond +-" +
                                                             std::to_string(kMaxGeometryMm));
    }
  }
  return Verdict::Ok();
}

}  // namespace

Verdict ValidateRigCommand(const proto::RigCommand& command, const Limits& limits) {
  if (Verdict v = internal::CheckSchema(command.schema_version()); !v.ok) return v;
  if (Verdict v = CheckSender(command.sender(), limits); !v.ok) return v;
  return CheckMillimetres("commands_mm", command.commands_mm(), kRigChambers, kRigChambers);
}

Verdict ValidateRigControl(const proto::RigControl& control, const Limits& limits) {
  if (Verdict v = internal::CheckSchema(control.schema_version()); !v.ok) return v;
  if (Verdict v = CheckSender(control.sender(), limits); !v.ok) return v;
  if (control.action() != proto::RigControl::ESTOP &&
      control.action() != proto::RigControl::RELEASE) {
    return Verdict::Reject(RejectReason::kBadShape,
                           "action " + std::to_string(control.action()) + " unknown");
  }
  if (control.reason().size() > limits.max_identity_field_bytes) {
    return Verdict::Reject(RejectReason::kBadShape,
                           "reason of " + std::to_string(control.reason().size()) + " bytes");
  }
  return Verdict::Ok();
}

Verdict ValidateRigState(const proto::RigState& state, const Limits& limits) {
  if (Verdict v = internal::CheckSchema(state.schema_version()); !v.ok) return v;
  if (Verdict v = CheckSender(state.sender(), limits); !v.ok) return v;
  if (!proto::RigState::Status_IsValid(state.status()) ||
      state.status() == proto::RigState::STATUS_UNSPECIFIED) {
    return Verdict::Reject(RejectReason::kBadShape,
                           "status " + std::to_string(state.status()) + " unknown");
  }
  if (Verdict v = CheckMillimetres("applied_mm", state.applied_mm(), kRigChambers, kRigChambers);
      !v.ok) {
    return v;
  }
  if (Verdict v = CheckMillimetres("tip_mm", state.tip_mm(), 3, 0); !v.ok) return v;
  if (Verdict v = CheckMillimetres("lengths_mm", state.lengths_mm(), kRigChambers, 0); !v.ok) {
    return v;
  }
  if (!std::isfinite(state.driver_latency_s()) || !std::isfinite(state.control_step_s())) {
    return Verdict::Reject(RejectReason::kNonFinite, "timing is non-finite");
  }
  if (state.status_text().size() > 4 * limits.max_identity_field_bytes) {
    return Verdict::Reject(RejectReason::kBadShape, "status_text too long");
  }
  return Verdict::Ok();
}

}  // namespace softarm::wire
