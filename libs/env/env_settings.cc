#include "libs/env/env_settings.h"

#include <cmath>
#include <sstream>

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
                {"task_region.min_length_mm", task_region.min_length_mm},
                {"task_region.max_length_mm", task_region.max_length_mm},
                {"task_region.min_start_distance_mm", task_region.min_start_distance_mm},
                {"observation.error_scale", observation.error_scale},
                {"max_increment_mm", max_increment_mm}};
  for (const auto& f : finite) {
    if (!std::isfinite(f.value)) return Bad(f.key, "must be finite", f.value);
  }
  if (reward.success_threshold_mm <= 0) {
    return Bad("reward.success_threshold_mm", "must be > 0", reward.success_threshold_mm);
  }
  if (task_region.min_length_mm < arm.min_length_mm) {
    return Bad("task_region.min_length_mm", "must be >= arm.min_length_mm",
               task_region.min_length_mm);
  }
  if (task_region.max_length_mm > arm.max_length_mm) {
    return Bad("task_region.max_length_mm", "must be <= arm.max_length_mm",
               task_region.max_length_mm);
  }
  if (task_region.max_length_mm <= task_region.min_length_mm) {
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
      .Add("axis", &RewardSettings::axis_coeff, "weight of the per-axis errors (paper 0.0003)");
  config::Keys<TaskRegion> task;
  task.Add("min_length_mm", &TaskRegion::min_length_mm,
           "training targets: lower end of the chamber-length box, mm")
      .Add("max_length_mm", &TaskRegion::max_length_mm,
           "training targets: upper end of the chamber-length box, mm");
  config::Keys<EnvSettings> keys;
  keys.Add("max_steps", &EnvSettings::max_steps, "steps per episode (truncation)",
           config::InRange(1, 1'000'000))
      .Add("max_increment_mm", &EnvSettings::max_increment_mm, "mm per action unit",
           config::Positive<double>())
      .Add(
          "error_scale", [](EnvSettings& s) -> double& { return s.observation.error_scale; },
          "observation scale of the tip error, 1/mm", config::Positive<double>())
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
      .AddCheck([](const EnvSettings& s) -> std::optional<std::string> {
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
