// The model-based controllers of an arm with actuation dynamics (libs/actuation), in the
// policy's action space (command increments in units of EnvSettings::CommandStepMm()):
//
// - Quasi-static: what a user starts with. It believes each chamber sits at the static
//   map of its command, takes the IK baseline's step (at most max_increment_mm per
//   chamber) from there towards the goal, and sends the static map's inverse of the
//   result. Exact on an arm whose actuation is a static map; blind to dead time, lag and
//   hysteresis.
// - Compensating: the IK step from the model's chamber lengths, aimed `horizon` steps
//   ahead (the dead time), and per chamber the command whose predicted length, half the
//   slowest lag later, comes closest (ArmActuator::PredictiveCommand): it leads the lag
//   and crosses the hysteresis band, within the command step. Aiming at the first step
//   a command reaches overshoots the lag, and the hysteresis keeps the overshoot (2.6 mm
//   held on the actuation issue's arm); half a lag later held 0.10 mm, a whole lag
//   0.80 mm (slower, some targets not reached in 200 steps): docs/reproduction.md. The teacher of
//   training and the second baseline of the evaluation.
//
// Contract: const and stateless (the actuator passed in holds the state); no allocation
// beyond the IK solve's; `out` receives 6 actions in [-1, 1].
#ifndef SOFTARM_LIBS_ENV_ACTUATED_IK_H_
#define SOFTARM_LIBS_ENV_ACTUATED_IK_H_

#include <Eigen/Core>

#include "libs/actuation/actuator.h"
#include "libs/arm/ik.h"
#include "libs/arm/pcc_model.h"
#include "libs/env/env_settings.h"

namespace softarm::env {

class ActuatedIk {
 public:
  // `model` must outlive this.
  ActuatedIk(const arm::PccModel& model, const EnvSettings& settings);

  void QuasiStaticAction(const actuation::ArmActuator& actuator, const Eigen::Vector3d& goal,
                         float* out) const;
  // `goal_ahead` is the goal horizon() steps from now (the current goal for a still one).
  void CompensatingAction(const actuation::ArmActuator& actuator, const Eigen::Vector3d& goal_ahead,
                          float* out) const;
  int horizon() const { return horizon_; }

 private:
  const arm::PccModel& model_;
  arm::IkController ik_;
  double length_step_mm_;
  double command_step_mm_;
  double lo_, hi_;
  int horizon_;
  int settle_ = 0;  // PredictiveCommand's settle_steps
};

}  // namespace softarm::env

#endif  // SOFTARM_LIBS_ENV_ACTUATED_IK_H_
