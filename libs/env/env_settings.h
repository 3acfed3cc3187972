// Settings of the paper's reach/track MDP: reward eq. (1), episode limits, the region
// training targets come from, and the observation scaling the networks see.
//
// Contract: plain settings; Validate() returns the first problem as a message naming the
// config key ("env.<key>" or "arm.<key>"), or nullopt. The rules are the keys' (each
// key's range, then one cross-field check), so settings built in code and a loaded
// configuration are held to the same ones.
#ifndef SOFTARM_LIBS_ENV_ENV_SETTINGS_H_
#define SOFTARM_LIBS_ENV_ENV_SETTINGS_H_

#include <optional>
#include <string>

#include "libs/actuation/actuation_params.h"
#include "libs/arm/arm_params.h"
#include "libs/config/keys.h"
#include "libs/env/observation.h"

namespace softarm::env {

// The paper's observation size: (target - tip) on x, y, z, then the previous action. A
// layout may differ (observation.h); use ObservationSize(settings.observation).
inline constexpr int kObsDim = 9;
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
  // Penalty for chamber lengths near their bounds (paper: none). Each chamber within
  // bound_margin_mm of arm.min/max_length_mm costs bound_coeff * (1 - gap / margin)^2 per
  // step. The arm is redundant (six lengths, three tip coordinates): without it a policy
  // can drift along the redundancy into a bound, where the pinned chamber leaves the tip
  // short of one direction of control. 0 for either turns it off.
  double bound_coeff = 0.0;
  double bound_margin_mm = 0.0;
};

// Where training targets come from: the tip of the arm with every chamber length drawn
// uniformly from [min_length_mm, max_length_mm]. Every target is reachable by
// construction. With whole_arm the box is the arm's own bounds (arm.min_length_mm ..
// arm.max_length_mm), whatever they are: the whole workspace, curled poses included. The
// paper preset's box (150..195) covers the chamber lengths that reach all of the paper's
// targets and trajectory end points (159.3 .. 191.9 mm, notes' table) with margin.
struct TaskRegion {
  // Lower end of the chamber-length box targets are drawn from, mm.
  double min_length_mm = 150.0;
  // Upper end of that box, mm.
  double max_length_mm = 195.0;
  // Use the arm's bounds instead of min/max_length_mm.
  bool whole_arm = false;
  // Targets closer than this to the start tip are redrawn (they would be solved at
  // step 0 and teach nothing), mm.
  double min_start_distance_mm = 10.0;
};

// Where an episode starts.
enum class StartMode {
  kStraight,  // every chamber at arm.initial_length_mm (the paper)
  kPrevious,  // where the previous episode of the env ended (the first one: straight)
  kRandom,    // lengths uniform in the arm's bounds
};

// How training targets move. A fraction of episodes gets a moving target, its speed
// uniform in [0, max_speed_mm_per_step]: a smooth curve that is the tip of a path in
// chamber-length space (reachable by construction, chained from one random
// configuration to the next), a short straight line, or a small horizontal circle
// (lines and circles may leave the workspace near its edge; the reward still teaches
// the closest approach).
struct TargetMotion {
  // Fraction of episodes with a moving target (0: every target fixed, the paper).
  double moving_fraction = 0.0;
  double max_speed_mm_per_step = 3.0;
  // Of the moving ones: fractions that are lines and circles; the rest are curves.
  double line_fraction = 0.25;
  double circle_fraction = 0.25;
};

struct EnvSettings {
  // Arm geometry and chamber bounds.
  arm::ArmParams arm;
  // Reward eq. (1).
  RewardSettings reward;
  // Training target region.
  TaskRegion task_region;
  // Observation layout and scaling (observation.h). The error is multiplied by a scale
  // so that the errors that matter, a few mm around the goal, are not lost next to the
  // O(1) previous action; far errors (up to ~300 mm) then reach ~15.
  ObservationLayout observation;
  // Episode starts.
  StartMode start = StartMode::kStraight;
  // Moving training targets.
  TargetMotion motion;
  // Episodes are truncated (not terminated) after this many steps (paper: 200).
  int max_steps = 200;
  // An action of +-1 moves a chamber by this many mm (paper: 1).
  double max_increment_mm = 1.0;
  // The paper ends an episode when the target is reached. False keeps the episode going
  // until max_steps (the "hold" variant: the policy must also stay on target).
  bool terminate_on_success = true;
  // Command to chamber (libs/actuation; mounted as "actuation.*"): the policy's actions
  // are command increments, the chambers follow through this model. Ideal by default.
  actuation::ActuationParams actuation;

  // mm per action unit: actuation.max_command_step_mm, or max_increment_mm when that is 0.
  double CommandStepMm() const {
    return actuation.max_command_step_mm > 0 ? actuation.max_command_step_mm : max_increment_mm;
  }

  std::optional<std::string> Validate() const;
};

// The chamber-length box targets come from: task_region, or the arm's bounds with whole_arm.
TaskRegion ResolvedTaskRegion(const EnvSettings& settings);

// The configuration keys of EnvSettings (mounted as "env.*"): reward.*, task.*, the
// episode and observation knobs. The arm is mounted separately ("arm.*": play, eval and
// calibration share it), so these keys leave `arm` alone.
config::Keys<EnvSettings> EnvSettingsKeys();

}  // namespace softarm::env

#endif  // SOFTARM_LIBS_ENV_ENV_SETTINGS_H_
