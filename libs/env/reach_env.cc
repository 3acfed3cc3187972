#include "libs/env/reach_env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "libs/arm/pcc_kernel.h"
#include "libs/env/reward.h"

namespace softarm::env {

arm::Lengths SampleLengths(double min_length_mm, double max_length_mm, SplitMix64& rng) {
  arm::Lengths l;
  for (int k = 0; k < arm::kNumChambers; ++k) {
    l[k] = min_length_mm + (max_length_mm - min_length_mm) * rng.Uniform();
  }
  return l;
}

namespace {

// SampleTarget() that also returns the lengths the target is the tip of.
Eigen::Vector3d SampleTargetLengths(const arm::PccModel& model, const TaskRegion& region,
                                    SplitMix64& rng, const Eigen::Vector3d& start,
                                    arm::Lengths* lengths) {
  Eigen::Vector3d target;
  // Redraw the rare targets next to the start; bounded so a degenerate region cannot hang.
  for (int attempt = 0; attempt < 64; ++attempt) {
    *lengths = SampleLengths(region.min_length_mm, region.max_length_mm, rng);
    target = model.Tip(*lengths);
    if ((target - start).norm() >= region.min_start_distance_mm) break;
  }
  return target;
}

}  // namespace

Eigen::Vector3d SampleTarget(const arm::PccModel& model, const TaskRegion& region, SplitMix64& rng,
                             const Eigen::Vector3d& start_tip) {
  arm::Lengths l;
  return SampleTargetLengths(model, region, rng, start_tip, &l);
}

Eigen::Vector3d SampleTarget(const arm::PccModel& model, const TaskRegion& region,
                             SplitMix64& rng) {
  return SampleTarget(model, region, rng, model.Tip(model.InitialLengths()));
}

namespace {

struct KernelConstants {
  arm::kernel::ArmConstants arm;
  RewardSettings reward;
  double max_increment_mm;
  int max_steps;
  bool terminate_on_success;
  double min_length_mm;
  double max_length_mm;
};

// The arithmetic of one step for every env, over contiguous structure-of-arrays rows.
// A separate function because GCC honours __restrict on parameters, which is what lets
// it vectorise this loop (four envs per AVX2 instruction).
void StepKernel(size_t n, const double* __restrict len, const float* __restrict act,
                const double* __restrict target, double* __restrict tip,
                double* __restrict dist_out, float* __restrict reward_out,
                uint8_t* __restrict term_out, uint8_t* __restrict trunc_out, int* __restrict steps,
                const KernelConstants k) {
  const RewardSettings& rs = k.reward;
  const double eps2 = rs.success_threshold_mm * rs.success_threshold_mm;
  const double action_coeff_mm = rs.action_coeff * k.max_increment_mm;
  // BoundPenalty() without its branch: a zero coefficient when the term is off.
  const bool bound_on = rs.bound_coeff > 0 && rs.bound_margin_mm > 0;
  const double bound_coeff = bound_on ? rs.bound_coeff : 0.0;
  const double inv_margin = bound_on ? 1.0 / rs.bound_margin_mm : 0.0;
  const uint8_t stop_on_success = k.terminate_on_success;
  for (size_t i = 0; i < n; ++i) {
    const double l[arm::kNumChambers] = {len[i],         len[n + i],     len[2 * n + i],
                                         len[3 * n + i], len[4 * n + i], len[5 * n + i]};
    double p[3];
    arm::kernel::PlacedTip(l, k.arm, p);
    const double ex = target[i] - p[0];
    const double ey = target[n + i] - p[1];
    const double ez = target[2 * n + i] - p[2];
    tip[i] = p[0];
    tip[n + i] = p[1];
    tip[2 * n + i] = p[2];
    const double action_l1 = std::abs(act[i]) + std::abs(act[n + i]) + std::abs(act[2 * n + i]) +
                             std::abs(act[3 * n + i]) + std::abs(act[4 * n + i]) +
                             std::abs(act[5 * n + i]);
    const double d2 = ex * ex + ey * ey + ez * ez;
    const double dist = std::sqrt(d2);
    // Eq. (1), as ComputeReward() in reward.h (a test keeps the two equal).
    const bool success = d2 <= eps2;
    const double miss =
        -rs.distance_coeff * dist - rs.axis_coeff * (std::abs(ex) + std::abs(ey) + std::abs(ez));
    dist_out[i] = dist;
    const double hit = rs.success_reward - rs.inside_distance_coeff * dist;
    const double bound = BoundDepthSquares(l, k.min_length_mm, k.max_length_mm, inv_margin);
    reward_out[i] = static_cast<float>((success ? hit : miss) - action_coeff_mm * action_l1 -
                                       bound_coeff * bound);
    const int count = steps[i] + 1;
    steps[i] = count;
    // Bitwise, not short-circuit, operators keep the loop free of branches.
    const uint8_t term = stop_on_success & static_cast<uint8_t>(success);
    term_out[i] = term;
    trunc_out[i] = static_cast<uint8_t>(term ^ 1u) & static_cast<uint8_t>(count >= k.max_steps);
  }
}

const EnvSettings& Checked(const EnvSettings& settings) {
  if (auto error = settings.Validate()) throw std::invalid_argument(*error);
  return settings;
}

}  // namespace

BatchedReachEnv::BatchedReachEnv(const EnvSettings& settings, int num_envs, uint64_t seed)
    : settings_(Checked(settings)),
      region_(ResolvedTaskRegion(settings)),
      model_(settings.arm),
      num_envs_(num_envs),
      obs_dim_(ObservationSize(settings.observation)),
      lengths_(static_cast<size_t>(arm::kNumChambers) * num_envs),
      tip_(3 * static_cast<size_t>(num_envs)),
      target_(3 * static_cast<size_t>(num_envs)),
      target_velocity_(3 * static_cast<size_t>(num_envs)),
      motion_(num_envs),
      prev_action_(static_cast<size_t>(kActionDim) * num_envs),
      steps_(num_envs),
      episodes_(num_envs),
      obs_(static_cast<size_t>(obs_dim_) * num_envs),
      next_obs_(static_cast<size_t>(obs_dim_) * num_envs),
      reward_(num_envs),
      terminated_(num_envs),
      truncated_(num_envs),
      distance_(num_envs) {
  if (num_envs < 1) throw std::invalid_argument("num_envs must be >= 1");
  if (!settings_.actuation.IsIdeal()) {
    commands_.resize(lengths_.size());
    actuators_.assign(
        num_envs, actuation::ArmActuator(settings_.actuation, settings_.arm.initial_length_mm,
                                         settings_.arm.min_length_mm, settings_.arm.max_length_mm));
  }
  rng_.reserve(num_envs);
  for (int i = 0; i < num_envs; ++i) {
    SplitMix64 mixer(seed ^ (0xD1B54A32D192ED03ULL * (static_cast<uint64_t>(i) + 1)));
    rng_.emplace_back(mixer.Next());
  }
  ResetAll();
}

void BatchedReachEnv::ResetAll() {
  for (int i = 0; i < num_envs_; ++i) Reset(i);
}

void BatchedReachEnv::Reset(int env) {
  arm::Lengths start = model_.InitialLengths();
  bool continuing = false;
  if (settings_.start == StartMode::kPrevious && episodes_[env] > 0) {
    start = lengths(env);
    continuing = true;  // the actuation keeps its state (hysteresis has memory)
  } else if (settings_.start == StartMode::kRandom) {
    start = SampleLengths(settings_.arm.min_length_mm, settings_.arm.max_length_mm, rng_[env]);
  }
  arm::Lengths target_lengths;
  const Eigen::Vector3d target =
      SampleTargetLengths(model_, region_, rng_[env], model_.Tip(start), &target_lengths);
  if (!continuing) start = RestActuation(env, start);
  StartEpisode(env, start, target);
  DrawMotion(env, target_lengths);
}

void BatchedReachEnv::Reset(int env, const Eigen::Vector3d& target) {
  StartEpisode(env, RestActuation(env, model_.InitialLengths()), target);
}

void BatchedReachEnv::ResetTo(int env, const arm::Lengths& lengths, const Eigen::Vector3d& target) {
  StartEpisode(env, RestActuation(env, model_.Clamp(lengths)), target);
}

void BatchedReachEnv::ResetTo(int env, const actuation::ArmActuator& actuator,
                              const Eigen::Vector3d& target) {
  arm::Lengths start;
  if (actuators_.empty()) {
    for (int k = 0; k < arm::kNumChambers; ++k) start[k] = actuator.state(k).command;
  } else {
    actuators_[env] = actuator;
    for (int k = 0; k < arm::kNumChambers; ++k) {
      commands_[k * num_envs_ + env] = actuator.state(k).command;
      start[k] = std::clamp(actuator.lengths()[k], settings_.arm.min_length_mm,
                            settings_.arm.max_length_mm);
    }
  }
  StartEpisode(env, model_.Clamp(start), target);
}

arm::Lengths BatchedReachEnv::RestActuation(int env, const arm::Lengths& lengths) {
  if (actuators_.empty()) return lengths;
  // The quasi-static commands for those lengths, within the command bounds; the chambers
  // settle where those commands take them.
  const double lo = settings_.arm.min_length_mm;
  const double hi = settings_.arm.max_length_mm;
  actuation::ArmActuator& a = actuators_[env];
  actuation::ArmActuator::Chambers c;
  for (int k = 0; k < arm::kNumChambers; ++k)
    c[k] = std::clamp(a.StaticCommand(k, lengths[k]), lo, hi);
  a.Rest(c);
  arm::Lengths settled;
  for (int k = 0; k < arm::kNumChambers; ++k) {
    commands_[k * num_envs_ + env] = c[k];
    settled[k] = std::clamp(a.lengths()[k], lo, hi);
  }
  return settled;
}

void BatchedReachEnv::SkipSteps(int env, int steps) {
  if (steps < 0 || steps >= settings_.max_steps) {
    throw std::invalid_argument("SkipSteps: " + std::to_string(steps) + " not in [0, " +
                                std::to_string(settings_.max_steps) + ")");
  }
  steps_[env] += steps;
}

void BatchedReachEnv::StartEpisode(int env, const arm::Lengths& start,
                                   const Eigen::Vector3d& target) {
  const size_t n = num_envs_;
  for (int k = 0; k < arm::kNumChambers; ++k) lengths_[k * n + env] = start[k];
  for (int k = 0; k < kActionDim; ++k) prev_action_[k * n + env] = 0.0f;
  const Eigen::Vector3d tip = model_.Tip(start);
  for (int k = 0; k < 3; ++k) {
    tip_[k * n + env] = tip[k];
    target_[k * n + env] = target[k];
    target_velocity_[k * n + env] = 0.0;
  }
  motion_[env] = Motion();
  steps_[env] = 0;
  ++episodes_[env];
  distance_[env] = (target - tip).norm();
  RefreshObservation(env);
}

void BatchedReachEnv::DrawMotion(int env, const arm::Lengths& target_lengths) {
  const TargetMotion& m = settings_.motion;
  if (m.moving_fraction <= 0 || m.max_speed_mm_per_step <= 0) return;
  SplitMix64& rng = rng_[env];
  if (rng.Uniform() >= m.moving_fraction) return;
  Motion& mo = motion_[env];
  mo.speed = m.max_speed_mm_per_step * rng.Uniform();
  const double kind = rng.Uniform();
  const Eigen::Vector3d target = this->target(env);
  if (kind < m.line_fraction) {
    mo.kind = MotionKind::kLine;
    Eigen::Vector3d d(2 * rng.Uniform() - 1, 2 * rng.Uniform() - 1, 2 * rng.Uniform() - 1);
    mo.direction = d.norm() > 1e-6 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::UnitX();
    mo.origin = target;
    mo.extent = 10.0 + 50.0 * rng.Uniform();
  } else if (kind < m.line_fraction + m.circle_fraction) {
    mo.kind = MotionKind::kCircle;
    mo.extent = 10.0 + 30.0 * rng.Uniform();
    mo.origin = target - Eigen::Vector3d(mo.extent, 0, 0);
  } else {
    mo.kind = MotionKind::kCurve;
    mo.from = target_lengths;
    mo.to = SampleLengths(region_.min_length_mm, region_.max_length_mm, rng);
    mo.u = 0;
  }
}

Eigen::Vector3d BatchedReachEnv::AdvanceMotion(int env) {
  Motion& mo = motion_[env];
  mo.travelled += mo.speed;
  switch (mo.kind) {
    case MotionKind::kFixed:
      break;
    case MotionKind::kLine: {
      // Back and forth along the segment, so the target stays where it started.
      const double period = 2 * mo.extent;
      const double phase = std::fmod(mo.travelled, period);
      return mo.origin + mo.direction * (phase <= mo.extent ? phase : period - phase);
    }
    case MotionKind::kCircle: {
      const double angle = mo.travelled / mo.extent;
      return mo.origin + mo.extent * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0);
    }
    case MotionKind::kCurve: {
      // Step the length-space parameter so that the tip moves about `speed` mm: the
      // local tip speed per unit u, by a finite difference.
      const Eigen::Vector3d now = model_.Tip(mo.from + mo.u * (mo.to - mo.from));
      constexpr double kH = 1e-3;
      const double rate = (model_.Tip(mo.from + (mo.u + kH) * (mo.to - mo.from)) - now).norm() / kH;
      mo.u += rate > 1e-9 ? mo.speed / rate : 1.0;
      if (mo.u >= 1.0) {
        // Chain on to a new random configuration.
        mo.from = mo.to;
        mo.to = SampleLengths(region_.min_length_mm, region_.max_length_mm, rng_[env]);
        mo.u = 0;
      }
      return model_.Tip(mo.from + mo.u * (mo.to - mo.from));
    }
  }
  return target(env);
}

void BatchedReachEnv::SetTarget(int env, const Eigen::Vector3d& target) {
  const size_t n = num_envs_;
  for (int k = 0; k < 3; ++k) {
    target_velocity_[k * n + env] = target[k] - target_[k * n + env];
    target_[k * n + env] = target[k];
  }
  distance_[env] = (target - tip(env)).norm();
  RefreshObservation(env);
}

void BatchedReachEnv::SetMeasuredTip(int env, const Eigen::Vector3d& tip) {
  const size_t n = num_envs_;
  for (int k = 0; k < 3; ++k) tip_[k * n + env] = tip[k];
  distance_[env] = (target(env) - tip).norm();
  RefreshObservation(env);
}

void BatchedReachEnv::WriteObservation(int env, float* row) const {
  const size_t n = num_envs_;
  double error[3], velocity[3], lengths[arm::kNumChambers];
  float action[kActionDim];
  for (int k = 0; k < 3; ++k) {
    error[k] = target_[k * n + env] - tip_[k * n + env];
    velocity[k] = target_velocity_[k * n + env];
  }
  for (int k = 0; k < kActionDim; ++k) action[k] = prev_action_[k * n + env];
  if (actuators_.empty()) {
    for (int k = 0; k < arm::kNumChambers; ++k) lengths[k] = lengths_[k * n + env];
    BuildObservation(settings_.observation,
                     {error, action, lengths, velocity, settings_.arm.min_length_mm,
                      settings_.arm.max_length_mm},
                     row);
    return;
  }
  double estimate[arm::kNumChambers], pending[arm::kNumChambers], band[arm::kNumChambers],
      direction[arm::kNumChambers];
  ActuationInputs(actuators_[env], estimate, pending, band, direction);
  for (int k = 0; k < arm::kNumChambers; ++k) lengths[k] = commands_[k * n + env];
  ObservationInputs in{
      error, action, lengths, velocity, settings_.arm.min_length_mm, settings_.arm.max_length_mm};
  in.estimate_mm = estimate;
  in.pending_mm = pending;
  in.hysteresis_state = band;
  in.direction = direction;
  BuildObservation(settings_.observation, in, row);
}

void ActuationInputs(const actuation::ArmActuator& a, double* estimate, double* pending,
                     double* band, double* direction) {
  for (int k = 0; k < actuation::kChambers; ++k) {
    const actuation::ChamberState& s = a.state(k);
    const actuation::ChamberModel& m = a.chamber(k);
    estimate[k] = s.length;
    pending[k] = s.command - s.lag;
    const double half = m.plays > 0 ? m.radius[m.plays - 1] : 0.0;
    band[k] =
        half > 0 ? std::clamp((actuation::HysteresisOutput(m, s) - s.lag) / half, -1.0, 1.0) : 0.0;
    direction[k] = s.direction;
  }
}

void BatchedReachEnv::RefreshObservation(int env) {
  WriteObservation(env, &obs_[static_cast<size_t>(env) * obs_dim_]);
}

void BatchedReachEnv::Step(std::span<const float> actions) {
  if (actions.size() != static_cast<size_t>(num_envs_) * kActionDim) {
    throw std::invalid_argument("BatchedReachEnv::Step: actions must hold num_envs x 6 floats");
  }
  const size_t n = num_envs_;
  const double lo = settings_.arm.min_length_mm;
  const double hi = settings_.arm.max_length_mm;
  const double inc = settings_.CommandStepMm();

  // Three passes so that the middle one, all the arithmetic, is a branch-free loop over
  // contiguous arrays that the compiler vectorises; the outer two only transpose between
  // the row-major actions/observations and the structure of arrays.
  const float* __restrict in = actions.data();
  float* __restrict act = prev_action_.data();
  // The action moves the commands; with ideal actuation those are the lengths.
  double* __restrict len = actuators_.empty() ? lengths_.data() : commands_.data();
  uint64_t nonfinite = 0;
  for (int k = 0; k < kActionDim; ++k) {
    for (size_t i = 0; i < n; ++i) {
      const float a = in[i * kActionDim + k];
      const bool finite = (a - a) == 0.0f;  // false for NaN and +-inf, without branches
      nonfinite += !finite;
      const float clipped = std::min(1.0f, std::max(-1.0f, finite ? a : 0.0f));
      act[k * n + i] = clipped;
      len[k * n + i] = std::min(hi, std::max(lo, len[k * n + i] + clipped * inc));
    }
  }
  nonfinite_actions_ += nonfinite;
  if (!actuators_.empty()) ApplyActuation();

  StepKernel(n, lengths_.data(), prev_action_.data(), target_.data(), tip_.data(), distance_.data(),
             reward_.data(), terminated_.data(), truncated_.data(), steps_.data(),
             KernelConstants{model_.constants(), settings_.reward, inc, settings_.max_steps,
                             settings_.terminate_on_success, lo, hi});

  // Moving targets advance after the reward (measured against the target the action was
  // chosen for), so the next state shows the next target and its velocity.
  for (size_t i = 0; i < n; ++i) {
    if (motion_[i].kind == MotionKind::kFixed) {
      for (int k = 0; k < 3; ++k) target_velocity_[k * n + i] = 0.0;
    } else {
      const Eigen::Vector3d next = AdvanceMotion(static_cast<int>(i));
      for (int k = 0; k < 3; ++k) {
        target_velocity_[k * n + i] = next[k] - target_[k * n + i];
        target_[k * n + i] = next[k];
      }
    }
  }
  const size_t dim = obs_dim_;
  float* __restrict next = next_obs_.data();
  float* __restrict now = obs_.data();
  for (size_t i = 0; i < n; ++i) {
    WriteObservation(static_cast<int>(i), &now[i * dim]);
    std::copy_n(&now[i * dim], dim, &next[i * dim]);
  }
}

void BatchedReachEnv::ApplyActuation() {
  const size_t n = num_envs_;
  const double lo = settings_.arm.min_length_mm;
  const double hi = settings_.arm.max_length_mm;
  actuation::ArmActuator::Chambers c;
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < arm::kNumChambers; ++k) c[k] = commands_[k * n + i];
    const actuation::ArmActuator::Chambers& l = actuators_[i].Step(c);
    // A chamber stops at its mechanical bounds whatever the map promises.
    for (int k = 0; k < arm::kNumChambers; ++k) lengths_[k * n + i] = std::clamp(l[k], lo, hi);
  }
}

int BatchedReachEnv::ResetFinished() {
  int count = 0;
  for (int i = 0; i < num_envs_; ++i) {
    if (terminated_[i] || truncated_[i]) {
      Reset(i);
      ++count;
    }
  }
  return count;
}

arm::Lengths BatchedReachEnv::lengths(int env) const {
  arm::Lengths l;
  for (int k = 0; k < arm::kNumChambers; ++k) l[k] = lengths_[k * num_envs_ + env];
  return l;
}

arm::Lengths BatchedReachEnv::commands(int env) const {
  if (actuators_.empty()) return lengths(env);
  arm::Lengths c;
  for (int k = 0; k < arm::kNumChambers; ++k) c[k] = commands_[k * num_envs_ + env];
  return c;
}

Eigen::Vector3d BatchedReachEnv::tip(int env) const {
  return {tip_[env], tip_[num_envs_ + env], tip_[2 * num_envs_ + env]};
}

Eigen::Vector3d BatchedReachEnv::target(int env) const {
  return {target_[env], target_[num_envs_ + env], target_[2 * num_envs_ + env]};
}

}  // namespace softarm::env
