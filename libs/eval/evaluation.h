// The evaluation suite: scores a controller on position tasks (the paper's two targets and
// a seeded held-out set) and tracking tasks (the paper's two lines, a circle and a helix),
// without exploration noise, and condenses the results into one documented score.
//
// Protocol. Position: the arm starts straight; the controller runs for position_steps
// steps even after reaching (the episode does not end on success). success = the tip came
// within success_threshold_mm; steps_to_reach = first such step; steady-state error = mean
// distance over the last steady_state_window steps, which must all come after reaching
// (else the task counts as failed). Tracking: the target moves along the trajectory, one
// point per step; the error of step t is |tip after action t - target(t)|; mean and max
// are taken after the settle period. Tracking runs at every speed of tracking_speeds
// (names get "@<speed>" past the first speed) over the standard trajectories and
// workspace_curves random smooth curves ("curve_<i>": the tip of a path through
// random chamber lengths of the task region, resampled to the speed).
//
// Unreachable. MarkUnreachable() runs the IK baseline over the suite once, with ideal
// actuation (reachability is the geometry's, not the actuation's); a task the
// baseline cannot do (position: not held; tracking: max error above the threshold) is
// reported with unreachable = true and left out of every aggregate, for the policy and
// the baseline alike. The aggregates' tracking numbers (tracking_mean/max_mm, the bars,
// the precision goal) are over the speeds up to kPrecisionMaxSpeed; the faster ones are
// in by_speed.
//
// Score (higher is better): 100 * position success rate - mean steady-state error (mm)
// - mean tracking error (mm), where a failed position task contributes its final-window
// mean error. It ranks success first (one task in 20 is worth 5 points) and then
// precision of holding and tracking.
//
// Model mismatch. With EvalSettings::plant_arm the tasks are still drawn on, and the
// controller still built for, the training arm, but a second arm with the plant's
// parameters is driven too, and errors, success and traces are measured on that arm.
// Open loop (plant_feedback = false), the controller steps on the training model, as a
// schedule computed offline would, and the plant is commanded that schedule's chamber
// lengths (clamped to its own bounds); closed loop, the controller observes the plant
// (tip feedback from a sensor) and its increments drive it.
//
// Contract: deterministic for a deterministic controller; single-threaded; allocates its
// traces. The controller is called once per step for a whole batch of environments.
#ifndef SOFTARM_LIBS_EVAL_EVALUATION_H_
#define SOFTARM_LIBS_EVAL_EVALUATION_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "libs/arm/pcc_model.h"
#include "libs/config/keys.h"
#include "libs/env/controller.h"
#include "libs/env/env_settings.h"
#include "libs/env/reach_env.h"
#include "libs/env/tasks.h"

namespace softarm::eval {

// Fills `actions` (num_envs x 6, row-major, in [-1, 1]) for the envs' current state
// (libs/env/controller.h).
using Controller = env::Controller;

struct EvalSettings {
  // Steps each position task runs (the policy keeps running after reaching).
  int position_steps = 200;
  // Steady-state error is the mean over this many final steps.
  int steady_state_window = 50;
  // Size and seed of the held-out position set (never the training stream).
  int heldout_count = 20;
  std::uint64_t heldout_seed = 20261212;
  // Tracking speed (mm per step) and settle period at each trajectory's start.
  double tracking_speed_mm_per_step = env::kDefaultTrackingSpeed;
  int settle_steps = env::kDefaultSettleSteps;
  // Also run the circle and helix, not only the paper's lines.
  bool include_curves = true;
  // Sequences of targets, each held sequence_hold_steps, the next from where the last
  // ended (0 sequences: none).
  int sequence_count = 0;
  int sequence_length = 5;
  int sequence_hold_steps = 100;
  // Tracking speeds, mm per step; empty means {tracking_speed_mm_per_step}.
  std::vector<double> tracking_speeds;
  // Random smooth curves through the task region, per speed; their settle period (the
  // arm goes from straight to anywhere in the workspace) and length.
  int workspace_curves = 0;
  int curve_settle_steps = 120;
  double curve_length_mm = 120;
  // Keep per-step traces (for plots and `play`); off saves memory in the evaluator.
  bool keep_traces = true;
  // The arm the actions act on, when it differs from the training arm (see above).
  std::optional<arm::ArmParams> plant_arm;
  // The plant's actuation, when it differs from the model's (with or without plant_arm).
  std::optional<actuation::ActuationParams> plant_actuation;
  // With plant_arm: the controller observes the plant (true) or the training model (false).
  bool plant_feedback = false;
};

// The configuration keys of the evaluation suite (mounted as "evaluator.*").
config::Keys<EvalSettings> EvalSettingsKeys();

struct StepTrace {
  arm::Lengths lengths;   // the measured arm's chamber lengths
  arm::Lengths commands;  // what the controller sent (== lengths with ideal actuation)
  Eigen::Vector3d tip;
  Eigen::Vector3d target;
  double error_mm;
};

struct TaskResult {
  std::string name;
  bool tracking = false;
  bool unreachable = false;          // the IK baseline cannot do it; left out of aggregates
  double speed_mm_per_step = 0;      // tracking
  bool success = false;              // position: reached and held through the window
  int steps_to_reach = -1;           // position: first step within the threshold, -1 never
  double final_error_mm = 0;         // error after the last step
  double steady_state_error_mm = 0;  // position: mean over the final window
  double mean_error_mm = 0;          // tracking: after the settle period
  double max_error_mm = 0;           // tracking: after the settle period
  int max_error_step = -1;           // tracking: the step of max_error_mm (0 = first step)
  std::vector<StepTrace> trace;      // when keep_traces
};

// Tracking at one speed, over its reachable trajectories.
struct SpeedResult {
  double speed_mm_per_step = 0;
  int count = 0;
  int unreachable = 0;
  double mean_mm = 0;  // mean of the per-trajectory means
  double max_mm = 0;
};

struct EvalReport {
  std::vector<TaskResult> tasks;
  std::vector<SpeedResult> by_speed;
  int unreachable_count = 0;
  double position_success_rate = 0;
  double steady_state_mean_mm = 0;
  double steady_state_p95_mm = 0;
  double steady_state_max_mm = 0;
  double tracking_mean_mm = 0;
  double tracking_max_mm = 0;
  double mean_steps_to_reach = 0;  // over the tasks that were reached
  double score = 0;
  // The paper's bars: every position task within 5 mm with steady-state <= 3 mm, and
  // every tracking error <= 5 mm.
  bool meets_paper_bars = false;
};

// The goal past the paper's bars: at least kPrecisionSuccessRate of the (reachable)
// position tasks held, steady-state p95 <= kPrecisionSteadyStateP95Mm and max <=
// kPrecisionSteadyStateMm, and every tracking error (speeds up to kPrecisionMaxSpeed)
// <= kPrecisionTrackingMm.
inline constexpr double kPrecisionSuccessRate = 0.99;
inline constexpr double kPrecisionSteadyStateP95Mm = 1.0;
inline constexpr double kPrecisionSteadyStateMm = 2.0;
inline constexpr double kPrecisionTrackingMm = 2.0;
inline constexpr double kPrecisionMaxSpeed = 2.0;
inline bool MeetsPrecisionGoal(double position_success_rate, double steady_state_p95_mm,
                               double steady_state_max_mm, double tracking_max_mm) {
  return position_success_rate >= kPrecisionSuccessRate &&
         steady_state_p95_mm <= kPrecisionSteadyStateP95Mm &&
         steady_state_max_mm <= kPrecisionSteadyStateMm && tracking_max_mm <= kPrecisionTrackingMm;
}

// The ranking of reports (GoalTier(), Outranks()) is libs/eval/ranking.h.

// The q-quantile (q in [0, 1]) by linear interpolation between order statistics; 0 for
// an empty sample. The suite's p95 is Percentile(errors, 0.95).
double Percentile(std::vector<double> values, double q);

// The tasks of one suite, built once (deterministic for the settings) and reused for
// every evaluation; `unreachable` holds the names MarkUnreachable() found.
struct EvalSuite {
  std::vector<env::PositionTask> positions;
  std::vector<std::vector<env::PositionTask>> sequences;
  std::vector<env::Trajectory> trajectories;
  std::vector<double> trajectory_speeds;  // per trajectory
  std::vector<std::string> unreachable;
};

EvalSuite BuildSuite(const env::EnvSettings& env_settings, const EvalSettings& settings);
// Runs the IK baseline over the suite and records the tasks it cannot do; returns its
// report (with those tasks flagged). Costs one evaluation of the baseline.
EvalReport MarkUnreachable(const env::EnvSettings& env_settings, const EvalSettings& settings,
                           EvalSuite* suite);

EvalReport Evaluate(const env::EnvSettings& env_settings, const EvalSettings& settings,
                    const EvalSuite& suite, const Controller& controller);
// Builds the suite and evaluates (nothing marked unreachable).
EvalReport Evaluate(const env::EnvSettings& env_settings, const EvalSettings& settings,
                    const Controller& controller);

// Runs one tracking trajectory or one position target (for `softarm play`), with traces.
TaskResult RunTrajectory(const env::EnvSettings& env_settings, const env::Trajectory& trajectory,
                         const Controller& controller);
TaskResult RunPosition(const env::EnvSettings& env_settings, const env::PositionTask& task,
                       int steps, int steady_state_window, const Controller& controller);
// Both, from `start` lengths (clamped to the bounds) instead of the straight pose.
TaskResult RunTrajectoryFrom(const env::EnvSettings& env_settings,
                             const env::Trajectory& trajectory, const arm::Lengths& start,
                             const Controller& controller);
TaskResult RunPositionFrom(const env::EnvSettings& env_settings, const env::PositionTask& task,
                           int steps, int steady_state_window, const arm::Lengths& start,
                           const Controller& controller);

// A smooth curve through the workspace: the tip along a path through `waypoints`
// random chamber configurations of `region` (linear in length space between them),
// resampled to `speed_mm_per_step` along the tip path, `length_mm` long, after
// `settle_steps` at its first point.
env::Trajectory WorkspaceCurve(std::string name, const arm::PccModel& model,
                               const env::TaskRegion& region, double length_mm,
                               double speed_mm_per_step, int settle_steps, std::uint64_t seed);

// The fastest any chamber must move along `trajectory` (after its settle period) for the
// tip to follow it exactly: IK is solved at every point, warm-started from the previous
// solution (from `start` at the first point), and the largest per-step length change is
// returned, mm per step. Compare with EnvSettings::max_increment_mm, the arm's limit.
// Returns +infinity when a point is unreachable.
double PeakChamberRate(const arm::PccModel& model, const env::Trajectory& trajectory,
                       const arm::Lengths& start);

// The damped-least-squares IK baseline as a Controller (each step: IK from the current
// lengths to the current target, increments clipped to one action). On an env with
// actuation dynamics it is quasi-static (env::ActuatedIk::QuasiStaticAction): the static
// map's inverse of the IK step, as a user would start.
Controller IkBaselineController(const arm::PccModel& model, double max_increment_mm);
// The model-based compensator (env::ActuatedIk::CompensatingAction): IK step aimed past
// the dead time, predictive inverse of the env's actuation model. The IK baseline on an
// env with ideal actuation.
Controller CompensatorController();

}  // namespace softarm::eval

#endif  // SOFTARM_LIBS_EVAL_EVALUATION_H_
