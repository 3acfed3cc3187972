#include "libs/env/env_settings.h"

#include <stdexcept>

#include "libs/config/loader.h"

namespace softarm::env {
namespace {

// The one check across env's fields (the per-field ranges are on the keys).
std::optional<std::string> CrossFieldProblem(const EnvSettings& s) {
  if (auto error = ValidateLayout(s.observation)) return "env." + *error;
  if (s.motion.line_fraction + s.motion.circle_fraction > 1) {
    return "env.task.line_fraction + env.task.circle_fraction must be <= 1 (got " +
           config::FormatDouble(s.motion.line_fraction + s.motion.circle_fraction) + ")";
  }
  // With whole_arm the box is the arm's; min/max_length_mm are not used.
  if (s.task_region.whole_arm) return std::nullopt;
  const TaskRegion& r = s.task_region;
  if (r.min_length_mm < s.arm.min_length_mm) {
    return "env.task.min_length_mm must be >= arm.min_length_mm (got " +
           config::FormatDouble(r.min_length_mm) + " < " +
           config::FormatDouble(s.arm.min_length_mm) + ")";
  }
  if (r.max_length_mm > s.arm.max_length_mm) {
    return "env.task.max_length_mm must be <= arm.max_length_mm (got " +
           config::FormatDouble(r.max_length_mm) + " > " +
           config::FormatDouble(s.arm.max_length_mm) + ")";
  }
  if (r.max_length_mm <= r.min_length_mm) {
    return "env.task.max_length_mm must be > env.task.min_length_mm (got " +
           config::FormatDouble(r.max_length_mm) + " <= " + config::FormatDouble(r.min_length_mm) +
           ")";
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> EnvSettings::Validate() const {
  if (auto error = arm.Validate()) return error;
  if (auto error = actuation.Validate()) return error;
  for (int k = 0; k < actuation::kChambers; ++k) {
    if (auto where = actuation::MapNotRisingAt(actuation, k, arm.initial_length_mm,
                                               arm.min_length_mm, arm.max_length_mm)) {
      return "actuation.map_gain, actuation.map_quadratic_per_mm, actuation.map_cubic_per_mm2: "
             "chamber " +
             std::to_string(k + 1) + "'s static map does not rise at " +
             config::FormatDouble(*where) +
             " mm (it must rise over arm.min_length_mm.."
             "arm.max_length_mm)";
    }
  }
  // The rules live once, in the keys; settings built in code pass the same ones.
  static const config::Keys<EnvSettings> keys = EnvSettingsKeys();
  return config::FirstProblem(keys, *this, "env.");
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
      .Add("success", &RewardSettings::success_reward, "reward inside the threshold (paper 500)",
           config::Finite<double>())
      .Add("distance", &RewardSettings::distance_coeff,
           "weight of the distance outside (paper 0.001)", config::Finite<double>())
      .Add("inside", &RewardSettings::inside_distance_coeff,
           "weight of the distance inside (paper 0)", config::Finite<double>())
      .Add("action", &RewardSettings::action_coeff, "weight of the action L1 norm (paper 0.05)",
           config::Finite<double>())
      .Add("axis", &RewardSettings::axis_coeff, "weight of the per-axis errors (paper 0.0003)",
           config::Finite<double>())
      .Add("bound_coeff", &RewardSettings::bound_coeff,
           "penalty per chamber at its length bound, falling quadratically to 0 at "
           "bound_margin_mm from it (paper 0: off)",
           config::AtLeast(0.0))
      .Add("bound_margin_mm", &RewardSettings::bound_margin_mm,
           "distance from a length bound where the bound penalty starts, mm (0: off)",
           config::AtLeast(0.0));
  config::Keys<TaskRegion> task;
  task.Add("min_length_mm", &TaskRegion::min_length_mm,
           "training targets: lower end of the chamber-length box, mm", config::Finite<double>())
      .Add("max_length_mm", &TaskRegion::max_length_mm,
           "training targets: upper end of the chamber-length box, mm", config::Finite<double>())
      .Add("whole_arm", &TaskRegion::whole_arm,
           "training targets from the arm's whole length range (arm.min/max_length_mm) "
           "instead of task.min/max_length_mm")
      .Add("min_start_distance_mm", &TaskRegion::min_start_distance_mm,
           "training targets closer than this to the start tip are drawn again, mm",
           config::AtLeast(0.0));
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
      .AddCheck(CrossFieldProblem);
  return keys;
}

}  // namespace softarm::env
