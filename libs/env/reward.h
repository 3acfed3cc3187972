// The paper's reward eq. (1) as a pure function, shared by the environment and by
// hindsight relabelling in the learner (which recomputes rewards for new goals).
//
// Contract: pure, inline, allocation-free; `error` is target - tip (mm), `action_mm` the
// applied increments (mm). Success means |error| <= success_threshold_mm.
#ifndef SOFTARM_LIBS_ENV_REWARD_H_
#define SOFTARM_LIBS_ENV_REWARD_H_

#include <algorithm>
#include <cmath>

#include "libs/env/env_settings.h"

namespace softarm::env {

struct RewardResult {
  double reward;
  bool success;
};

template <typename ActionT>
inline RewardResult ComputeReward(const RewardSettings& s, double ex, double ey, double ez,
                                  const ActionT* action_mm) {
  double action_l1 = 0.0;
  for (int k = 0; k < kActionDim; ++k) action_l1 += std::abs(static_cast<double>(action_mm[k]));
  const double dist = std::sqrt(ex * ex + ey * ey + ez * ez);
  const bool success = dist <= s.success_threshold_mm;
  const double miss =
      -s.distance_coeff * dist - s.axis_coeff * (std::abs(ex) + std::abs(ey) + std::abs(ez));
  const double hit = s.success_reward - s.inside_distance_coeff * dist;
  return {(success ? hit : miss) - s.action_coeff * action_l1, success};
}

// Sum over the six chambers of (1 - gap / margin)^2 inside the margin, given 1 / margin:
// branch-free, so the environment's vectorised step kernel calls it too.
inline double BoundDepthSquares(const double* lengths_mm, double min_mm, double max_mm,
                                double inv_margin) {
  double sum = 0.0;
  for (int k = 0; k < kActionDim; ++k) {
    const double gap = std::min(lengths_mm[k] - min_mm, max_mm - lengths_mm[k]);
    const double depth = std::max(0.0, 1.0 - gap * inv_margin);
    sum += depth * depth;
  }
  return sum;
}

// The bound term of RewardSettings (subtracted from ComputeReward's reward); it depends on
// the lengths after the action only, not on the goal, so hindsight keeps it as it was.
inline double BoundPenalty(const RewardSettings& s, const double* lengths_mm, double min_mm,
                           double max_mm) {
  if (!(s.bound_coeff > 0) || !(s.bound_margin_mm > 0)) return 0.0;
  return s.bound_coeff * BoundDepthSquares(lengths_mm, min_mm, max_mm, 1.0 / s.bound_margin_mm);
}

}  // namespace softarm::env

#endif  // SOFTARM_LIBS_ENV_REWARD_H_
