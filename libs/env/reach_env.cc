#include "libs/env/reach_env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "libs/arm/pcc_kernel.h"
#include "libs/env/reward.h"

namespace softarm::env {

Eigen::Vector3d SampleTarget(const arm::PccModel& model, const TaskRegion& region,
                             SplitMix64& rng) {
  const Eigen::Vector3d start = model.Tip(model.InitialLengths());
  Eigen::Vector3d target;
  // Redraw the rare targets next to the start; bounded so a degenerate region cannot hang.
  for (int attempt = 0; attempt < 64; ++attempt) {
    arm::Lengths l;
    for (int k = 0; k < arm::kNumChambers; ++k) {
      l[k] = region.min_length_mm + (region.max_length_mm - region.min_length_mm) * rng.Uniform();
    }
    target = model.Tip(l);
    if ((target - start).norm() >= region.min_start_distance_mm) break;
  }
  return target;
}

namespace {

const EnvSettings& Checked(const EnvSettings& settings) {
  if (auto error = settings.Validate()) throw std::invalid_argument(*error);
  return settings;
}

}  // namespace

BatchedReachEnv::BatchedReachEnv(const EnvSettings& settings, int num_envs, uint64_t seed)
    : settings_(Checked(settings)),
      model_(settings.arm),
      num_envs_(num_envs),
      lengths_(static_cast<size_t>(arm::kNumChambers) * num_envs),
      tip_(3 * static_cast<size_t>(num_envs)),
      target_(3 * static_cast<size_t>(num_envs)),
      prev_action_(static_cast<size_t>(kActionDim) * num_envs),
      steps_(num_envs),
      episodes_(num_envs),
      obs_(static_cast<size_t>(kObsDim) * num_envs),
      next_obs_(static_cast<size_t>(kObsDim) * num_envs),
      reward_(num_envs),
      terminated_(num_envs),
      truncated_(num_envs),
      distance_(num_envs) {
  if (num_envs < 1) throw std::invalid_argument("num_envs must be >= 1");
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
  Reset(env, SampleTarget(model_, settings_.task_region, rng_[env]));
}

void BatchedReachEnv::Reset(int env, const Eigen::Vector3d& target) {
  const size_t n = num_envs_;
  for (int k = 0; k < arm::kNumChambers; ++k) {
    lengths_[k * n + env] = settings_.arm.initial_length_mm;
  }
  for (int k = 0; k < kActionDim; ++k) prev_action_[k * n + env] = 0.0f;
  const Eigen::Vector3d tip = model_.Tip(model_.InitialLengths());
  for (int k = 0; k < 3; ++k) {
    tip_[k * n + env] = tip[k];
    target_[k * n + env] = target[k];
  }
  steps_[env] = 0;
  ++episodes_[env];
  distance_[env] = (target - tip).norm();
  RefreshObservation(env);
}

void BatchedReachEnv::SetTarget(int env, const Eigen::Vector3d& target) {
  const size_t n = num_envs_;
  for (int k = 0; k < 3; ++k) target_[k * n + env] = target[k];
  distance_[env] = (target - tip(env)).norm();
  RefreshObservation(env);
}

void BatchedReachEnv::RefreshObservation(int env) {
  const size_t n = num_envs_;
  const double scale = settings_.observation.error_scale;
  float* row = &obs_[static_cast<size_t>(env) * kObsDim];
  for (int k = 0; k < 3; ++k) {
    row[k] = static_cast<float>((target_[k * n + env] - tip_[k * n + env]) * scale);
  }
  for (int k = 0; k < kActionDim; ++k) row[3 + k] = prev_action_[k * n + env];
}

void BatchedReachEnv::Step(std::span<const float> actions) {
  if (actions.size() != static_cast<size_t>(num_envs_) * kActionDim) {
    throw std::invalid_argument("BatchedReachEnv::Step: actions must hold num_envs x 6 floats");
  }
  const size_t n = num_envs_;
  const double lo = settings_.arm.min_length_mm;
  const double hi = settings_.arm.max_length_mm;
  const double inc = settings_.max_increment_mm;
  const double d = settings_.arm.chamber_radius_mm;
  const double c = settings_.arm.connector_mm;
  const double scale = settings_.observation.error_scale;
  const RewardSettings& rs = settings_.reward;
  const int max_steps = settings_.max_steps;
  const bool stop_on_success = settings_.terminate_on_success;
  uint64_t nonfinite = 0;
  for (size_t i = 0; i < n; ++i) {
    const float* a = &actions[i * kActionDim];
    float act[kActionDim];
    double act_mm[kActionDim];
    double l[arm::kNumChambers];
    for (int k = 0; k < kActionDim; ++k) {
      const bool finite = std::isfinite(a[k]);
      nonfinite += !finite;
      act[k] = finite ? std::clamp(a[k], -1.0f, 1.0f) : 0.0f;
      act_mm[k] = static_cast<double>(act[k]) * inc;
      l[k] = std::clamp(lengths_[k * n + i] + act_mm[k], lo, hi);
      lengths_[k * n + i] = l[k];
      prev_action_[k * n + i] = act[k];
    }
    double tip[3];
    arm::kernel::Tip(l, d, c, tip);
    const double ex = target_[i] - tip[0];
    const double ey = target_[n + i] - tip[1];
    const double ez = target_[2 * n + i] - tip[2];
    tip_[i] = tip[0];
    tip_[n + i] = tip[1];
    tip_[2 * n + i] = tip[2];
    const RewardResult r = ComputeReward(rs, ex, ey, ez, act_mm);
    distance_[i] = std::sqrt(ex * ex + ey * ey + ez * ez);
    reward_[i] = static_cast<float>(r.reward);
    const int steps = ++steps_[i];
    const bool term = stop_on_success && r.success;
    terminated_[i] = term;
    truncated_[i] = !term && steps >= max_steps;
    float* next = &next_obs_[i * kObsDim];
    float* now = &obs_[i * kObsDim];
    next[0] = now[0] = static_cast<float>(ex * scale);
    next[1] = now[1] = static_cast<float>(ey * scale);
    next[2] = now[2] = static_cast<float>(ez * scale);
    for (int k = 0; k < kActionDim; ++k) next[3 + k] = now[3 + k] = act[k];
  }
  nonfinite_actions_ += nonfinite;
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

Eigen::Vector3d BatchedReachEnv::tip(int env) const {
  return {tip_[env], tip_[num_envs_ + env], tip_[2 * num_envs_ + env]};
}

Eigen::Vector3d BatchedReachEnv::target(int env) const {
  return {target_[env], target_[num_envs_ + env], target_[2 * num_envs_ + env]};
}

}  // namespace softarm::env
