// The paper's reach MDP for many environments at once (structure of arrays).
//
// State: the observation layout of EnvSettings::observation (observation.h; the paper's:
// (target - tip) * error_scale on x, y, z, then the previous action, 9 floats).
// Episodes start straight, where the previous one ended or at random lengths
// (EnvSettings::start); training targets are fixed or move (EnvSettings::motion): the
// reward of a step is measured against the target the action was chosen for, and the
// next state shows the target of the next step (so target_velocity is feed-forward).
// Action: six command increments in [-1, 1] (times EnvSettings::CommandStepMm()),
// commands clamped to the chamber bounds. With ideal actuation (the default) a command is
// the chamber's length at once, as in the paper; otherwise each env steps its own copy
// of the actuation model (libs/actuation) and the chambers follow it, their lengths held
// within the bounds; the reward and the tip use the chambers' lengths. Reward eq. (1). An episode
// terminates on reaching the target (when terminate_on_success) and is truncated after max_steps;
// the two are reported apart because a learner must bootstrap through truncation but not through
// termination.
//
// Contract: single-threaded; no allocation after construction; deterministic: each env
// owns an RNG stream derived from (seed, env index), so an env's trajectory depends
// neither on the batch size nor on other envs. Non-finite actions are applied as 0 and
// counted (nonfinite_actions()), never propagated into the state. The constructor throws
// std::invalid_argument when the settings fail Validate().
#ifndef SOFTARM_LIBS_ENV_REACH_ENV_H_
#define SOFTARM_LIBS_ENV_REACH_ENV_H_

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "libs/actuation/actuator.h"
#include "libs/arm/pcc_model.h"
#include "libs/env/env_settings.h"

namespace softarm::env {

// splitmix64: a tiny counter-based generator whose whole state is one integer, so it
// checkpoints trivially and gives independent per-env streams.
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed = 0) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  uint64_t state() const { return state_; }
  void set_state(uint64_t state) { state_ = state; }

 private:
  uint64_t state_;
};

// Draws a training target from the task region (reachable by construction), at least
// region.min_start_distance_mm from `start_tip` (the straight arm's tip when omitted).
Eigen::Vector3d SampleTarget(const arm::PccModel& model, const TaskRegion& region, SplitMix64& rng);
Eigen::Vector3d SampleTarget(const arm::PccModel& model, const TaskRegion& region, SplitMix64& rng,
                             const Eigen::Vector3d& start_tip);
// Chamber lengths uniform in [min_length_mm, max_length_mm].
arm::Lengths SampleLengths(double min_length_mm, double max_length_mm, SplitMix64& rng);

// The actuation blocks' inputs (observation.h) from an actuation model's state, 6 each:
// the chambers' lengths, command minus lag output (mm), the hysteresis band position in
// [-1, 1], the last command change's sign.
void ActuationInputs(const actuation::ArmActuator& actuator, double* estimate, double* pending,
                     double* band, double* direction);

class BatchedReachEnv {
 public:
  BatchedReachEnv(const EnvSettings& settings, int num_envs, uint64_t seed);

  int num_envs() const { return num_envs_; }
  const EnvSettings& settings() const { return settings_; }
  const arm::PccModel& model() const { return model_; }

  int obs_dim() const { return obs_dim_; }

  // Every env to a new episode (start per EnvSettings::start) with a freshly drawn
  // training target and motion.
  void ResetAll();
  // One env to a new episode: start per EnvSettings::start, target drawn from the task
  // region, moving or not per EnvSettings::motion.
  void Reset(int env);
  // One env back to the straight pose with a fixed `target` (evaluation).
  void Reset(int env, const Eigen::Vector3d& target);
  // One env at `lengths` (clamped to the bounds) with a fixed `target`; the actuation at
  // rest there (hysteresis centred).
  void ResetTo(int env, const arm::Lengths& lengths, const Eigen::Vector3d& target);
  // One env with its actuation in `actuator`'s state (a controller replaying a history),
  // at that actuator's lengths, with a fixed `target`.
  void ResetTo(int env, const actuation::ArmActuator& actuator, const Eigen::Vector3d& target);
  // Moves the target without resetting (tracking tasks, sequences); the observation's
  // target velocity becomes the move. Refreshes that observation.
  void SetTarget(int env, const Eigen::Vector3d& target);
  // Replaces this env's tip by a measured one (the tracker of a closed-loop controller,
  // `softarm drive --closed-loop`): distances() and the observation use it until the
  // next Step() computes the model's tip again. Lengths, commands, actuation untouched.
  void SetMeasuredTip(int env, const Eigen::Vector3d& tip);
  // True while this env's training target moves.
  bool target_moving(int env) const { return motion_[env].kind != MotionKind::kFixed; }

  // Applies one action per env: `actions` holds num_envs x kActionDim floats, row-major.
  // Afterwards next_observations(), rewards(), terminated(), truncated() describe the
  // step, and observations() equals next_observations() until ResetFinished().
  void Step(std::span<const float> actions);

  // Resets (with new training targets) every env whose episode ended in the last Step();
  // returns how many. Their rows of observations() then show the new episode.
  int ResetFinished();

  // num_envs x obs_dim(), row-major: the state each env is in now.
  std::span<const float> observations() const { return obs_; }
  // The state reached by the last Step(), before any reset (for the transition's s').
  std::span<const float> next_observations() const { return next_obs_; }
  std::span<const float> rewards() const { return reward_; }
  std::span<const uint8_t> terminated() const { return terminated_; }
  std::span<const uint8_t> truncated() const { return truncated_; }
  // Tip-to-target distance after the last step, mm.
  std::span<const double> distances() const { return distance_; }

  // The chambers' lengths (the actuation's output).
  arm::Lengths lengths(int env) const;
  // The commands last sent (equal to lengths() with ideal actuation).
  arm::Lengths commands(int env) const;
  bool ideal_actuation() const { return actuators_.empty(); }
  // The env's actuation model and its state; only without ideal actuation.
  const actuation::ArmActuator& actuator(int env) const { return actuators_[env]; }
  Eigen::Vector3d tip(int env) const;
  Eigen::Vector3d target(int env) const;
  // target(t) - target(t-1), mm per step (0 for a fixed target and after a reset).
  Eigen::Vector3d target_velocity(int env) const {
    return {target_velocity_[env], target_velocity_[num_envs_ + env],
            target_velocity_[2 * num_envs_ + env]};
  }
  int step_count(int env) const { return steps_[env]; }
  // Counts `steps` (0..max_steps-1) steps of env's current episode as already taken, so
  // that it is truncated that much earlier: a rollout staggers its envs' first episodes
  // this way, so that they do not all end (and flush their hindsight copies) at once.
  void SkipSteps(int env, int steps);
  // Episodes this env has started since construction (an episode id within the env).
  uint64_t episode_index(int env) const { return episodes_[env]; }
  uint64_t nonfinite_actions() const { return nonfinite_actions_; }

  // RNG stream of one env (to checkpoint or restore it).
  uint64_t rng_state(int env) const { return rng_[env].state(); }
  void set_rng_state(int env, uint64_t state) { rng_[env].set_state(state); }

 private:
  enum class MotionKind { kFixed, kCurve, kLine, kCircle };
  struct Motion {
    MotionKind kind = MotionKind::kFixed;
    double speed = 0;  // mm per step
    // Curve: the tip of lengths from + u (to - from).
    arm::Lengths from = arm::Lengths::Zero();
    arm::Lengths to = arm::Lengths::Zero();
    double u = 0;
    // Line start / circle centre, and the line's direction.
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
    double extent = 0;     // line length / circle radius, mm
    double travelled = 0;  // mm along the path
  };
  void RefreshObservation(int env);
  void WriteObservation(int env, float* row) const;
  void StartEpisode(int env, const arm::Lengths& lengths, const Eigen::Vector3d& target);
  void DrawMotion(int env, const arm::Lengths& target_lengths);
  Eigen::Vector3d AdvanceMotion(int env);

  void ApplyActuation();
  // Rests env's actuation at the commands for `lengths`; the lengths it settles at.
  arm::Lengths RestActuation(int env, const arm::Lengths& lengths);

  EnvSettings settings_;
  TaskRegion region_;  // ResolvedTaskRegion(settings_)
  arm::PccModel model_;
  int num_envs_;
  int obs_dim_;
  // Structure of arrays: lengths_[k * num_envs_ + i] is chamber k of env i, and so on.
  std::vector<double> lengths_;
  // Commands, same layout; used (and sized) only without ideal actuation.
  std::vector<double> commands_;
  std::vector<actuation::ArmActuator> actuators_;
  std::vector<double> tip_;
  std::vector<double> target_;
  std::vector<double> target_velocity_;
  std::vector<Motion> motion_;
  std::vector<float> prev_action_;
  std::vector<int> steps_;
  std::vector<uint64_t> episodes_;
  std::vector<SplitMix64> rng_;
  std::vector<float> obs_;
  std::vector<float> next_obs_;
  std::vector<float> reward_;
  std::vector<uint8_t> terminated_;
  std::vector<uint8_t> truncated_;
  std::vector<double> distance_;
  uint64_t nonfinite_actions_ = 0;
};

}  // namespace softarm::env

#endif  // SOFTARM_LIBS_ENV_REACH_ENV_H_
