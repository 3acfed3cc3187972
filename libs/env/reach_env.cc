#include "libs/env/reach_env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "libs/arm/pcc_kernel.h"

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

struct KernelConstants {
  arm::kernel::ArmConstants arm;
  RewardSettings reward;
  double max_increment_mm;
  int max_steps;
  bool terminate_on_success;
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
    reward_out[i] = static_cast<float>((success ? hit : miss) - action_coeff_mm * action_l1);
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
  const double scale = settings_.observation.error_scale;

  // Three passes so that the middle one, all the arithmetic, is a branch-free loop over
  // contiguous arrays that the compiler vectorises; the outer two only transpose between
  // the row-major actions/observations and the structure of arrays.
  const float* __restrict in = actions.data();
  float* __restrict act = prev_action_.data();
  double* __restrict len = lengths_.data();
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

  StepKernel(n, lengths_.data(), prev_action_.data(), target_.data(), tip_.data(), distance_.data(),
             reward_.data(), terminated_.data(), truncated_.data(), steps_.data(),
             KernelConstants{model_.constants(), settings_.reward, settings_.max_increment_mm,
                             settings_.max_steps, settings_.terminate_on_success});

  const double* target = target_.data();
  const double* tip = tip_.data();
  float* __restrict next = next_obs_.data();
  float* __restrict now = obs_.data();
  for (size_t i = 0; i < n; ++i) {
    float row[kObsDim];
    for (int k = 0; k < 3; ++k)
      row[k] = static_cast<float>((target[k * n + i] - tip[k * n + i]) * scale);
    for (int k = 0; k < kActionDim; ++k) row[3 + k] = act[k * n + i];
    for (int k = 0; k < kObsDim; ++k) next[i * kObsDim + k] = now[i * kObsDim + k] = row[k];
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

Eigen::Vector3d BatchedReachEnv::tip(int env) const {
  return {tip_[env], tip_[num_envs_ + env], tip_[2 * num_envs_ + env]};
}

Eigen::Vector3d BatchedReachEnv::target(int env) const {
  return {target_[env], target_[num_envs_ + env], target_[2 * num_envs_ + env]};
}

}  // namespace softarm::env
