#include "libs/rig/safety.h"

#include <algorithm>
#include <cmath>

namespace softarm::rig {

Enveloped ApplyEnvelope(const Envelope& e, const Commands& requested, const Commands& previous) {
  Enveloped out;
  for (int k = 0; k < kChambers; ++k) {
    double c = requested[k];
    if (!std::isfinite(c)) {
      c = previous[k];
      out.clamped = true;
    }
    if (c < e.min_mm[k] || c > e.max_mm[k]) {
      c = std::clamp(c, e.min_mm[k], e.max_mm[k]);
      out.clamped = true;
    }
    if (e.max_step_mm > 0 && std::fabs(c - previous[k]) > e.max_step_mm) {
      c = previous[k] + std::copysign(e.max_step_mm, c - previous[k]);
      out.rate_limited = true;
    }
    out.applied[k] = c;
  }
  return out;
}

}  // namespace softarm::rig
