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

}  // namespace softarm::env
