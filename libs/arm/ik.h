// Damped-least-squares inverse kinematics with chamber bounds, and the model-based
// baseline controller built on it.
//
// Contract: SolveIk() is deterministic, allocation-free apart from its result, and never
// throws for finite inputs; a target it cannot reach within `tolerance_mm` comes back with
// reached = false and the closest distance it found. Non-finite targets are reported as
// unreachable with an infinite error. Blocks only for its bounded iterations.
#ifndef SOFTARM_LIBS_ARM_IK_H_
#define SOFTARM_LIBS_ARM_IK_H_

#include <Eigen/Core>
#include <vector>

#include "libs/arm/pcc_model.h"

namespace softarm::arm {

struct IkSettings {
  // Success when the tip is this close to the target, mm.
  double tolerance_mm = 1e-4;
  // Levenberg-Marquardt iterations per start before giving up on that start.
  int max_iterations = 200;
  // Initial damping lambda (mm); adapted per iteration (halved on success, x4 on failure).
  double initial_damping = 1.0;
  // Give up on a start when the damping grows past this (a local minimum at the bounds).
  double max_damping = 1e6;
  // Largest change of any chamber per iteration, mm (a trust region that keeps the
  // linearisation honest on this strongly curved map).
  double max_step_mm = 10.0;
  // Extra deterministic restarts (spread over the length box) tried when the first start
  // fails; they separate "unreachable" from "stuck in a local minimum".
  int restarts = 8;
};

struct IkResult {
  bool reached = false;
  Lengths lengths = Lengths::Zero();  // the best lengths found, always within bounds
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  double error_mm = 0.0;  // |target - tip| at `lengths`
  int iterations = 0;     // over all starts
};

// Solves tip(lengths) = target from `start` (clamped to the bounds). From a given start
// the damped step gives the nearby, least-change solution, which is what a controller
// wants: small moves from where the arm is.
IkResult SolveIk(const PccModel& model, const Eigen::Vector3d& target, const Lengths& start,
                 const IkSettings& settings = IkSettings());

// The model-based baseline: at every step it solves IK from the current lengths to the
// current target and moves each chamber toward the solution by at most one full action
// (1 mm), which is exactly the output space of the RL policy. Stateless, so it tracks
// moving targets too.
class IkController {
 public:
  explicit IkController(const PccModel& model, double max_increment_mm = 1.0,
                        IkSettings settings = IkSettings());

  // Chamber increments for this step, each within [-max_increment_mm, max_increment_mm].
  // Unreachable targets move the arm toward the closest reachable point.
  Lengths Act(const Lengths& current, const Eigen::Vector3d& target) const;
  // Act() in action units (increments / max_increment_mm, each in [-1, 1]): the IK
  // baseline's action, as a policy would output it.
  Lengths Action(const Lengths& current, const Eigen::Vector3d& target) const {
    return Act(current, target) / max_increment_mm_;
  }

  // Runs Act() from `start` until the tip is within `tolerance_mm` of a fixed target or
  // `max_steps` pass; returns the increments applied, one entry per step.
  std::vector<Lengths> Plan(const Lengths& start, const Eigen::Vector3d& target,
                            double tolerance_mm, int max_steps) const;

 private:
  const PccModel& model_;
  double max_increment_mm_;
  IkSettings settings_;
};

}  // namespace softarm::arm

#endif  // SOFTARM_LIBS_ARM_IK_H_
