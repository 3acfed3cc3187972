#include "libs/env/env_settings.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace softarm::env {
namespace {

template <typename T>
std::string Bad(const char* key, const char* rule, T value) {
  std::ostringstream out;
  out << "env." << key << " " << rule << " (got " << value << ")";
  return out.str();
}

}  // namespace

std::optional<std::string> EnvSettings::Validate() const {
  if (auto error = arm.Validate()) return error;
  const struct {
    const char* key;
    double value;
  } finite[] = {{"reward.success_threshold_mm", reward.success_threshold_mm},
                {"reward.success_reward", reward.success_reward},
                {"reward.distance_coeff", reward.distance_coeff},
                {"reward.action_coeff", reward.action_coeff},
                {"reward.axis_coeff", reward.axis_coeff},
                {"reward.inside_distance_coeff", reward.inside_distance_coeff},
                {"reward.bound_coeff", reward.bound_coeff},
                {"reward.bound_margin_mm", reward.bound_margin_mm},
                {"task_region.min_length_mm", task_region.min_length_mm},
                {"task_region.max_length_mm", task_region.max_length_mm},
                {"task_region.min_start_distance_mm", task_region.min_start_distance_mm},
                {"observation.error_scale", observation.error_scale},
                {"max_increment_mm", max_increment_mm},
                {"task.moving_fraction", motion.moving_fraction},
                {"task.max_speed_mm_per_step", motion.max_speed_mm_per_step},
                {"task.line_fraction", motion.line_fraction},
                {"task.circle_fraction", motion.circle_fraction}};
  for (const auto& f : finite) {
    if (!std::isfinite(f.value)) return Bad(f.key, "must be finite", f.value);
  }
  if (reward.success_threshold_mm <= 0) {
    return Bad("reward.success_threshold_mm", "must be > 0", reward.success_threshold_mm);
  }
  if (auto error = ValidateLayout(observation)) return "env." + *error;
  if (!(motion.moving_fraction >= 0 && motion.moving_fraction <= 1)) {
    return Bad("task.moving_fraction", "must be in [0, 1]", motion.moving_fraction);
  }
  if (!(motion.max_speed_mm_per_step >= 0)) {
    return Bad("task.max_speed_mm_per_step", "must be >= 0", motion.max_speed_mm_per_step);
  }
  if (!(motion.line_fraction >= 0 && motion.circle_fraction >= 0 &&
        motion.line_fraction + motion.circle_fraction <= 1)) {
    return Bad("task.line_fraction", "and task.circle_fraction must be >= 0 with a sum <= 1",
               motion.line_fraction + motion.circle_fraction);
  }
  if (task_region.whole_arm) {
    // The box is the arm's; min/max_length_mm are not used.
  } else if (task_region.min_length_mm < arm.min_length_mm) {
    return Bad("task_region.min_length_mm", "must be >= arm.min_length_mm",
               task_region.min_length_mm);
  }
  if (!task_region.whole_arm && task_region.max_length_mm > arm.max_length_mm) {
    return Bad("task_region.max_length_mm", "must be <= arm.max_length_mm",
               task_region.max_length_mm);
  }
  if (!task_region.whole_arm && task_region.max_length_mm <= task_region.min_length_mm) {
    return Bad("task_region.max_length_mm", "must be > env.task_region.min_length_mm",
               task_region.max_length_mm);
  }
  if (task_region.min_start_distance_mm < 0) {
    return Bad("task_region.min_start_distance_mm", "must be >= 0",
               task_region.min_start_distance_mm);
  }
  if (observation.error_scale <= 0) {
    return Bad("observation.error_scale", "must be > 0", observation.error_scale);
  }
  if (max_steps < 1) return Bad("max_steps", "must be >= 1", max_steps);
  if (max_increment_mm <= 0) return Bad("max_increment_mm", "must be > 0", max_increment_mm);
  return std::nullopt;
}

TaskRegion ResolvedTaskRegion(const EnvSettings& settings) {
  TaskRegion r = settings.task_region;
  if (r.whole_arm) {
    r.min_length_mm = settings.arm.min_length_mm;
    r.max_length_mm = settings.arm.max_length_mm;
  }
  return r;
}

config::Keys<EnvSettings> EnvSettingsKeys() {
  config::Keys<RewardSettings> reward;
  reward
      .Add("threshold_mm", &RewardSettings::success_threshold_mm,
           "success threshold eps, mm (paper 5)", config::Positive<double>())
      .Add("success", &RewardSettings::success_reward, "reward inside the threshold (paper 500)")
      .Add("distance", &RewardSettings::distance_coeff,
           "weight of the distance outside (paper 0.001)")
      .Add("inside", &RewardSettings::inside_distance_coeff,
           "weight of the distance inside (paper 0)")
      .Add("action", &RewardSettings::action_coeff, "weight of the action L1 norm (paper 0.05)")
      .Add("axis", &RewardSettings::axis_coeff, "weight of the per-axis errors (paper 0.0003)")
      .Add("bound_coeff", &RewardSettings::bound_coeff,
           "penalty per chamber at its length bound, falling quadratically to 0 at "
           "bound_margin_mm from it (paper 0: off)",
           config::AtLeast(0.0))
      .Add("bound_margin_mm", &RewardSettings::bound_margin_mm,
           "distance from a length bound where the bound penalty starts, mm (0: off)",
           config::AtLeast(0.0));
  config::Keys<TaskRegion> task;
  task.Add("min_length_mm", &TaskRegion::min_length_mm,
           "training targets: lower end of the chamber-length box, mm")
      .Add("max_length_mm", &TaskRegion::max_length_mm,
           "training targets: upper end of the chamber-length box, mm")
      .Add("whole_arm", &TaskRegion::whole_arm,
           "training targets from the arm's whole length range (arm.min/max_length_mm) "
           "instead of task.min/max_length_mm");
  config::Keys<TargetMotion> motion;
  motion
      .Add("moving_fraction", &TargetMotion::moving_fraction,
           "fraction of training episodes whose target moves (paper 0)", config::InRange(0.0, 1.0))
      .Add("max_speed_mm_per_step", &TargetMotion::max_speed_mm_per_step,
           "moving targets: speed uniform in [0, this], mm per step", config::InRange(0.0, 100.0))
      .Add("line_fraction", &TargetMotion::line_fraction,
           "moving targets: fraction on straight lines", config::InRange(0.0, 1.0))
      .Add("circle_fraction", &TargetMotion::circle_fraction,
           "moving targets: fraction on circles (the rest: curves)", config::InRange(0.0, 1.0));
  config::Keys<EnvSettings> keys;
  keys.Add("max_steps", &EnvSettings::max_steps, "steps per episode (truncation)",
           config::InRange(1, 1'000'000))
      .Add("max_increment_mm", &EnvSettings::max_increment_mm, "mm per action unit",
           config::Positive<double>())
      .Add(
          "error_scale", [](EnvSettings& s) -> double& { return s.observation.error_scale; },
          "observation scale of the tip error, 1/mm", config::Positive<double>())
      .Add(
          "velocity_scale", [](EnvSettings& s) -> double& { return s.observation.velocity_scale; },
          "observation scale of the target velocity, steps/mm", config::Positive<double>())
      .Add(
          "error_fine_mm", [](EnvSettings& s) -> double& { return s.observation.error_fine_mm; },
          "the error_fine block is tanh(error / this), mm", config::Positive<double>())
      .AddCustom(
          "observation",
          "observation blocks in order: error, previous_action, lengths, "
          "target_velocity, error_fine (paper: error,previous_action)",
          "LIST",
          [](EnvSettings& s, std::string_view v) {
            s.observation.blocks = ParseObservationBlocks(v);
          },
          [](const EnvSettings& s) { return FormatObservationBlocks(s.observation.blocks); })
      .AddCustom(
          "start",
          "where episodes start: straight (paper), previous (where the last ended) "
          "or random (lengths uniform in the arm's bounds)",
          "MODE",
          [](EnvSettings& s, std::string_view v) {
            if (v == "straight") {
              s.start = StartMode::kStraight;
            } else if (v == "previous") {
              s.start = StartMode::kPrevious;
            } else if (v == "random") {
              s.start = StartMode::kRandom;
            } else {
              throw std::invalid_argument("must be straight, previous or random, got '" +
                                          std::string(v) + "'");
            }
          },
          [](const EnvSettings& s) {
            return std::string(s.start == StartMode::kStraight   ? "straight"
                               : s.start == StartMode::kPrevious ? "previous"
                                                                 : "random");
          })
      .AddCustom(
          "hold", "episodes go on after reaching (the hold variant; paper: false)", "BOOL",
          [](EnvSettings& s, std::string_view v) {
            s.terminate_on_success = !config::ParseBool(v);
          },
          [](const EnvSettings& s) {
            return std::string(s.terminate_on_success ? "false" : "true");
          })
      .Include("reward.", &EnvSettings::reward, reward)
      .Include("task.", &EnvSettings::task_region, task)
      .Include("task.", &EnvSettings::motion, motion)
      .AddCheck([](const EnvSettings& s) -> std::optional<std::string> {
        if (auto error = ValidateLayout(s.observation)) return "env." + *error;
        if (s.motion.line_fraction + s.motion.circle_fraction > 1) {
          return "env.task.line_fraction + env.task.circle_fraction must be <= 1";
        }
        if (s.task_region.whole_arm) return s.Validate();
        if (s.task_region.min_length_mm < s.arm.min_length_mm) {
          return "env.task.min_length_mm must be >= arm.min_length_mm";
        }
        if (s.task_region.max_length_mm > s.arm.max_length_mm) {
          return "env.task.max_length_mm must be <= arm.max_length_mm";
        }
        if (s.task_region.max_length_mm <= s.task_region.min_length_mm) {
          return "env.task.max_length_mm must be > env.task.min_length_mm";
        }
        return s.Validate();
      });
  return keys;
}

}  // namespace softarm::env
