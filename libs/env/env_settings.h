// Settings of the paper's reach/track MDP: reward eq. (1), episode limits, the region
// training targets come from, and the observation scaling the networks see.
//
// Contract: plain settings; Validate() returns the first problem as a message naming the
// config key ("env.<field>" or "arm.<field>"), or nullopt.
#ifndef SOFTARM_LIBS_ENV_ENV_SETTINGS_H_
#define SOFTARM_LIBS_ENV_ENV_SETTINGS_H_

#include <optional>
#include <string>

#include "libs/arm/arm_params.h"
#include "libs/config/keys.h"

namespace softarm::env {

inline constexpr int kObsDim = 9;     // (target - tip) on x, y, z, then the previous action
inline constexpr int kActionDim = 6;  // one increment per chamber

// Reward eq. (1) of the paper; err_d is the Euclidean tip error (mm), a the action in mm.
//   err_d >  eps: -distance_coeff err_d - action_coeff sum|a| - axis_coeff sum|err_axis|
//   err_d <= eps: success_reward - action_coeff sum|a| - inside_distance_coeff err_d
// inside_distance_coeff is ours (0 in the paper): it keeps rewarding precision inside
// the threshold, which the hold variant needs to settle well below eps.
struct RewardSettings {
  // Success threshold eps, mm (paper: 5).
  double success_threshold_mm = 5.0;
  // Reward on reaching the target (paper: 500).
  double success_reward = 500.0;
  // Weight of the Euclidean error (paper: 0.001 per mm).
  double distance_coeff = 0.001;
  // Weight of the action's L1 norm (paper: 0.05 per mm).
  double action_coeff = 0.05;
  // Weight of the per-axis absolute errors (paper: 0.0003 per mm).
  double axis_coeff = 0.0003;
  // Weight of the Euclidean error inside the threshold (paper: 0).
  double inside_distance_coeff = 0.0;
};

// Where training targets come from: the tip of the arm with every chamber length drawn
// uniformly from [min_length_mm, max_length_mm]. Every target is reachable by
// construction. The default box covers the chamber lengths that reach all of the paper's
// targets and trajectory end points (159.3 .. 191.9 mm, notes' table) with margin, while
// avoiding the curled poses (z down to -170 mm) that the full 120..200 box produces.
struct TaskRegion {
  // Lower end of the chamber-length box targets are drawn from, mm.
  double min_length_mm = 150.0;
  // Upper end of that box, mm.
  double max_length_mm = 195.0;
  // Targets closer than this to the start tip are redrawn (they would be solved at
  // step 0 and teach nothing), mm.
  double min_start_distance_mm = 10.0;
};

// How the networks see a state. The error is multiplied by a scale so that the errors
// that matter, a few mm around the goal, are not lost next to the O(1) previous action;
// far errors (up to ~300 mm) then reach ~15, which ReLU networks handle. 0.05 learned
// faster and held more precisely than 0.01 in the train-local sweeps
// (docs/tuning.md). Kept here, with the environment, so the learner holds no
// magic numbers.
struct ObservationScaling {
  // Position error (mm) is multiplied by this before it enters the observation.
  double error_scale = 0.05;
};

struct EnvSettings {
  // Arm geometry and chamber bounds.
  arm::ArmParams arm;
  // Reward eq. (1).
  RewardSettings reward;
  // Training target region.
  TaskRegion task_region;
  // Observation scaling.
  ObservationScaling observation;
  // Episodes are truncated (not terminated) after this many steps (paper: 200).
  int max_steps = 200;
  // An action of +-1 moves a chamber by this many mm (paper: 1).
  double max_increment_mm = 1.0;
  // The paper ends an episode when the target is reached. False keeps the episode going
  // until max_steps (the "hold" variant: the policy must also stay on target).
  bool terminate_on_success = true;

  std::optional<std::string> Validate() const;
};

// The configuration keys of EnvSettings (mounted as "env.*"): reward.*, task.*, the
// episode and observation knobs. The arm is mounted separately ("arm.*": play, eval and
// calibration share it), so these keys leave `arm` alone.
config::Keys<EnvSettings> EnvSettingsKeys();

}  // namespace softarm::env

#endif  // SOFTARM_LIBS_ENV_ENV_SETTINGS_H_
