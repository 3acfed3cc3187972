#include "libs/env/actuated_ik.h"

#include <algorithm>
#include <cmath>

namespace softarm::env {

ActuatedIk::ActuatedIk(const arm::PccModel& model, const EnvSettings& settings)
    : model_(model),
      ik_(model, settings.max_increment_mm),
      length_step_mm_(settings.max_increment_mm),
      command_step_mm_(settings.CommandStepMm()),
      lo_(settings.arm.min_length_mm),
      hi_(settings.arm.max_length_mm),
      horizon_(actuation::ArmActuator(settings.actuation, settings.arm.initial_length_mm,
                                      settings.arm.min_length_mm, settings.arm.max_length_mm)
                   .horizon_steps()) {
  double lag = 0;
  for (double tau : settings.actuation.lag_steps) lag = std::max(lag, tau);
  settle_ = static_cast<int>(std::lround(0.5 * lag));
}

void ActuatedIk::QuasiStaticAction(const actuation::ArmActuator& actuator,
                                   const Eigen::Vector3d& goal, float* out) const {
  arm::Lengths believed;
  for (int k = 0; k < arm::kNumChambers; ++k) {
    believed[k] = std::clamp(actuator.chamber(k).Map(actuator.state(k).command), lo_, hi_);
  }
  const arm::Lengths want = believed + ik_.Act(believed, goal);
  for (int k = 0; k < arm::kNumChambers; ++k) {
    const double c = actuator.state(k).command;
    const double u = std::clamp(actuator.StaticCommand(k, want[k]), lo_, hi_);
    out[k] = static_cast<float>(std::clamp((u - c) / command_step_mm_, -1.0, 1.0));
  }
}

void ActuatedIk::CompensatingAction(const actuation::ArmActuator& actuator,
                                    const Eigen::Vector3d& goal_ahead, float* out) const {
  arm::Lengths now;
  for (int k = 0; k < arm::kNumChambers; ++k) {
    now[k] = std::clamp(actuator.lengths()[k], lo_, hi_);
  }
  // Where the chambers should be `horizon` steps from now: towards the IK solution at
  // the length increment's pace (the pace the IK baseline keeps, which a lag can follow).
  const arm::IkResult ik = arm::SolveIk(model_, goal_ahead, now);
  const double reach = length_step_mm_ * horizon_;
  for (int k = 0; k < arm::kNumChambers; ++k) {
    const double desired = now[k] + std::clamp(ik.lengths[k] - now[k], -reach, reach);
    const double c = actuator.state(k).command;
    const double u = actuator.PredictiveCommand(k, desired, std::max(lo_, c - command_step_mm_),
                                                std::min(hi_, c + command_step_mm_), settle_);
    out[k] = static_cast<float>(std::clamp((u - c) / command_step_mm_, -1.0, 1.0));
  }
}

}  // namespace softarm::env
