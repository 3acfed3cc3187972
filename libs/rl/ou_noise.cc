#include "libs/rl/ou_noise.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "proto/checkpoint.pb.h"

namespace softarm::rl {

OuNoise::OuNoise(const OuNoiseSettings& settings, int num_envs, int action_dim, std::uint64_t seed)
    : settings_(settings), rng_(seed), standard_deviation_(settings.standard_deviation) {
  if (num_envs <= 0 || action_dim <= 0 || !(settings.sample_time > 0.0f)) {
    throw std::invalid_argument("OuNoise: need num_envs, action_dim and sample_time > 0");
  }
  x_ = Eigen::MatrixXf::Constant(action_dim, num_envs, settings.initial_value);
}

const Eigen::MatrixXf& OuNoise::Sample() {
  const double ts = settings_.sample_time;
  const double pull = settings_.mean_attraction_constant * ts;
  const double kick = standard_deviation_ * std::sqrt(ts);
  for (Eigen::Index e = 0; e < x_.cols(); ++e) {
    for (Eigen::Index d = 0; d < x_.rows(); ++d) {
      const double x = x_(d, e);
      x_(d, e) = static_cast<float>(x + pull * (settings_.mean - x) + kick * rng_.Normal());
    }
  }
  standard_deviation_ =
      std::max(standard_deviation_ * (1.0 - settings_.standard_deviation_decay_rate),
               static_cast<double>(settings_.standard_deviation_min));
  ++samples_;
  return x_;
}

void OuNoise::Reset(int env) { x_.col(env).setConstant(settings_.initial_value); }

void OuNoise::ResetAll() { x_.setConstant(settings_.initial_value); }

void OuNoise::SaveState(proto::OuNoiseState* state) const {
  state->set_num_envs(static_cast<std::uint32_t>(x_.cols()));
  state->set_action_dim(static_cast<std::uint32_t>(x_.rows()));
  state->mutable_x()->Assign(x_.data(), x_.data() + x_.size());
  state->set_standard_deviation(standard_deviation_);
  state->mutable_rng()->set_mt19937_64(rng_.SaveState());
  state->set_samples(static_cast<std::uint64_t>(samples_));
}

util::Status OuNoise::LoadState(const proto::OuNoiseState& state) {
  if (state.num_envs() != static_cast<std::uint32_t>(x_.cols()) ||
      state.action_dim() != static_cast<std::uint32_t>(x_.rows()) ||
      state.x_size() != static_cast<int>(x_.size())) {
    return util::BadInput("OU noise state: shape differs from the configured one");
  }
  if (!std::all_of(state.x().begin(), state.x().end(), [](float v) { return std::isfinite(v); }) ||
      !std::isfinite(state.standard_deviation()) || state.standard_deviation() < 0.0) {
    return util::BadInput("OU noise state: non-finite value");
  }
  Rng rng;
  SOFTARM_RETURN_IF_ERROR(rng.LoadState(state.rng().mt19937_64()));
  rng_ = rng;
  std::copy(state.x().begin(), state.x().end(), x_.data());
  standard_deviation_ = state.standard_deviation();
  samples_ = static_cast<std::int64_t>(state.samples());
  return util::OkStatus();
}

}  // namespace softarm::rl
