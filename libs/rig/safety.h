// The safety envelope every command passes before it reaches the driver: a non-finite
// value is replaced by the previous command, each chamber is clamped into its bounds,
// and its change from the previous applied command is limited to max_step_mm.
//
// Contract: pure, nothing blocks or fails. The result is always finite and inside the
// bounds when `previous` is (the rig starts from Envelope::initial_mm, which is).
#ifndef SOFTARM_LIBS_RIG_SAFETY_H_
#define SOFTARM_LIBS_RIG_SAFETY_H_

#include "libs/rig/rig_settings.h"

namespace softarm::rig {

struct Enveloped {
  Commands applied{};
  // Some chamber was outside its bounds (or not finite), some moved more than the rate.
  bool clamped = false;
  bool rate_limited = false;
};

Enveloped ApplyEnvelope(const Envelope& envelope, const Commands& requested,
                        const Commands& previous);

}  // namespace softarm::rig

#endif  // SOFTARM_LIBS_RIG_SAFETY_H_
