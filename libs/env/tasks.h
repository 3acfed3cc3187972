// The task suite: fixed position targets and tracking trajectories, the paper's and ours.
//
// Contract: pure construction, deterministic for a given seed. Trajectories are
// precomputed target sequences, one point per control step; a tracking episode feeds
// TargetAt(step) into the same state as a reach episode. Factory functions throw
// std::invalid_argument on nonsensical parameters (non-positive speed, empty point list).
#ifndef SOFTARM_LIBS_ENV_TASKS_H_
#define SOFTARM_LIBS_ENV_TASKS_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "libs/arm/pcc_model.h"
#include "libs/env/env_settings.h"

namespace softarm::env {

struct PositionTask {
  std::string name;
  Eigen::Vector3d target;
};

// The paper's two position targets, (162, 72, 307) and (-91, 147, 311) mm.
std::vector<PositionTask> PaperPositionTasks();

// `count` held-out targets drawn from the task region with their own seed (never the
// training stream), named "heldout_<i>".
std::vector<PositionTask> HeldOutPositionTasks(const arm::PccModel& model, const TaskRegion& region,
                                               int count, uint64_t seed);

class Trajectory {
 public:
  Trajectory(std::string name, std::vector<Eigen::Vector3d> points, int settle_steps);

  // Straight line a -> b at `speed_mm_per_step`, after `settle_steps` at a.
  static Trajectory Line(std::string name, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         double speed_mm_per_step, int settle_steps);
  // Horizontal circle (one turn) around `center`, starting at center + (radius, 0, 0).
  static Trajectory Circle(std::string name, const Eigen::Vector3d& center, double radius,
                           double speed_mm_per_step, int settle_steps);
  // Helix: the circle while z moves by `rise_mm` over `turns` turns.
  static Trajectory Helix(std::string name, const Eigen::Vector3d& center, double radius,
                          double rise_mm, double turns, double speed_mm_per_step, int settle_steps);
  // A user's timed points (step, x, y, z), strictly increasing steps starting at 0,
  // linearly interpolated per step. The first point is held for `settle_steps`.
  static Trajectory FromTimedPoints(std::string name,
                                    const std::vector<std::pair<int, Eigen::Vector3d>>& points,
                                    int settle_steps);

  const std::string& name() const { return name_; }
  // Total steps including the settle period.
  int num_steps() const { return static_cast<int>(points_.size()); }
  int settle_steps() const { return settle_steps_; }
  // Target at `step`; the last point is held past the end.
  const Eigen::Vector3d& TargetAt(int step) const;
  const std::vector<Eigen::Vector3d>& points() const { return points_; }

 private:
  std::string name_;
  std::vector<Eigen::Vector3d> points_;
  int settle_steps_;
};

// Default tracking speed, mm per step: slow next to the arm's limit, as in the paper's
// smooth lines.
inline constexpr double kDefaultTrackingSpeed = 0.5;
inline constexpr int kDefaultSettleSteps = 60;

// The paper's two lines: (30, 80, 339) -> (100, 170, 310) and (90, 30, 340) -> (170, 100, 300).
std::vector<Trajectory> PaperTrajectories(double speed_mm_per_step = kDefaultTrackingSpeed,
                                          int settle_steps = kDefaultSettleSteps);
// The paper's lines plus a circle and a helix inside the workspace.
std::vector<Trajectory> StandardTrajectories(double speed_mm_per_step = kDefaultTrackingSpeed,
                                             int settle_steps = kDefaultSettleSteps);
// Finds a named trajectory among StandardTrajectories(); throws std::invalid_argument
// listing the names when there is none.
Trajectory TrajectoryByName(const std::string& name,
                            double speed_mm_per_step = kDefaultTrackingSpeed,
                            int settle_steps = kDefaultSettleSteps);

}  // namespace softarm::env

#endif  // SOFTARM_LIBS_ENV_TASKS_H_
