#include "libs/nn/adam.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace softarm::nn {
namespace {

// The whole step in one pass over memory. A free function with restrict-qualified
// parameters: GCC vectorises it (vsqrtps/vdivps) where the same loop inside the member
// function stayed scalar.
bool FusedStep(std::size_t n, const float* __restrict p, const float* __restrict g,
               const float* __restrict m, const float* __restrict v, float* __restrict pm,
               float* __restrict pv, float* __restrict out, float grad_scale, float wd, float b1,
               float b2, float step_size, float inv_sqrt_bc2, float eps) {
  // x - x is 0 for finite x and NaN for inf or NaN, and NaN != 0; an integer OR keeps
  // the loop branch-free and vectorisable (a float sum would not vectorise without
  // -ffast-math).
  int non_finite = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float gi = grad_scale * g[i] + wd * p[i];
    const float mi = b1 * m[i] + (1.0f - b1) * gi;
    const float vi = b2 * v[i] + (1.0f - b2) * gi * gi;
    const float pi = p[i] - step_size * mi / (std::sqrt(vi) * inv_sqrt_bc2 + eps);
    pm[i] = mi;
    pv[i] = vi;
    out[i] = pi;
    non_finite |= static_cast<int>(pi - pi != 0.0f) | static_cast<int>(vi - vi != 0.0f);
  }
  return non_finite == 0;
}

}  // namespace

Adam::Adam(std::size_t num_params, const AdamSettings& settings)
    : settings_(settings),
      m_(num_params, 0.0f),
      v_(num_params, 0.0f),
      staged_m_(num_params, 0.0f),
      staged_v_(num_params, 0.0f) {}

bool Adam::Stage(std::span<const float> params, std::span<const float> grads, float grad_scale,
                 std::span<float> new_params) {
  const std::size_t n = m_.size();
  if (params.size() != n || grads.size() != n || new_params.size() != n) return false;
  const double t = static_cast<double>(step_ + 1);
  const double bc1 = 1.0 - std::pow(static_cast<double>(settings_.beta1), t);
  const double bc2 = 1.0 - std::pow(static_cast<double>(settings_.beta2), t);
  const float step_size = static_cast<float>(settings_.learning_rate / bc1);
  const float inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(bc2));
  return FusedStep(n, params.data(), grads.data(), m_.data(), v_.data(), staged_m_.data(),
                   staged_v_.data(), new_params.data(), grad_scale, settings_.weight_decay,
                   settings_.beta1, settings_.beta2, step_size, inv_sqrt_bc2, settings_.epsilon);
}

void Adam::Commit() {
  m_.swap(staged_m_);
  v_.swap(staged_v_);
  ++step_;
}

void Adam::Revert() {
  m_.swap(staged_m_);
  v_.swap(staged_v_);
  --step_;
}

util::Status Adam::SetState(std::int64_t step, std::span<const float> m, std::span<const float> v) {
  if (m.size() != m_.size() || v.size() != v_.size()) {
    return util::BadInput("adam state has " + std::to_string(m.size()) + "/" +
                          std::to_string(v.size()) + " moments, expected " +
                          std::to_string(m_.size()));
  }
  if (step < 0) {
    return util::BadInput("adam step count is negative");
  }
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (!std::isfinite(m[i]) || !std::isfinite(v[i]) || v[i] < 0.0f) {
      return util::BadInput("adam moments are not finite (index " + std::to_string(i) + ")");
    }
  }
  std::copy(m.begin(), m.end(), m_.begin());
  std::copy(v.begin(), v.end(), v_.begin());
  step_ = step;
  return util::OkStatus();
}

}  // namespace softarm::nn
