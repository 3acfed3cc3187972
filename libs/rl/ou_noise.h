// Ornstein-Uhlenbeck exploration noise with the MATLAB RL Toolbox's semantics
// (rl.option.OrnsteinUhlenbeckActionNoise), vectorised over many environments.
//
// Contract: each Sample() advances every environment's process by one step,
//   x += MeanAttractionConstant * (Mean - x) * SampleTime
//        + StandardDeviation * N(0, 1) * sqrt(SampleTime),
// then decays the (shared) StandardDeviation once:
//   StandardDeviation = max(StandardDeviation * (1 - StandardDeviationDecayRate),
//                           StandardDeviationMin).
// Reset(env) puts one environment's x back to InitialAction (MATLAB resets per episode)
// without touching the decayed standard deviation. Draws come from one seeded Rng in a
// fixed order (env-major, then action dimension), so a seed fixes the whole sequence.
// No allocation after construction; FromProto-style restore validates before applying.
#ifndef SOFTARM_LIBS_RL_OU_NOISE_H_
#define SOFTARM_LIBS_RL_OU_NOISE_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "libs/rl/rng.h"
#include "libs/util/result.h"

namespace softarm::proto {
class OuNoiseState;
}

namespace softarm::rl {

struct OuNoiseSettings {
  // Mean the process is pulled towards (MATLAB Mean).
  float mean = 0.0f;
  // Pull strength per unit time (MATLAB MeanAttractionConstant, default 0.15).
  float mean_attraction_constant = 0.15f;
  // Scale of the random increments (MATLAB StandardDeviation, default 0.3).
  float standard_deviation = 0.3f;
  // Fractional decay of standard_deviation per Sample() (MATLAB
  // StandardDeviationDecayRate); 0 keeps it constant.
  float standard_deviation_decay_rate = 0.0f;
  // Floor of the decayed standard deviation (MATLAB StandardDeviationMin).
  float standard_deviation_min = 0.0f;
  // Agent sample time Ts in seconds (MATLAB SampleTime, default 1).
  float sample_time = 1.0f;
  // Value x starts from and returns to on Reset() (MATLAB InitialAction).
  float initial_value = 0.0f;
};

class OuNoise {
 public:
  // Throws std::invalid_argument on non-positive sizes or sample time.
  OuNoise(const OuNoiseSettings& settings, int num_envs, int action_dim, std::uint64_t seed);

  // Advances every environment one step and returns x (action_dim x num_envs), valid
  // until the next call.
  const Eigen::MatrixXf& Sample();
  void Reset(int env);
  void ResetAll();

  const Eigen::MatrixXf& value() const { return x_; }
  double standard_deviation() const { return standard_deviation_; }
  std::int64_t samples() const { return samples_; }
  int num_envs() const { return static_cast<int>(x_.cols()); }
  int action_dim() const { return static_cast<int>(x_.rows()); }

  void SaveState(proto::OuNoiseState* state) const;
  // Validates shapes, finiteness and the RNG text; applies only if all pass.
  util::Status LoadState(const proto::OuNoiseState& state);  // BadInput, nothing changed

 private:
  OuNoiseSettings settings_;
  Rng rng_;
  // Kept in double: a decay rate like 1e-5 per step would stall in float.
  double standard_deviation_;
  std::int64_t samples_ = 0;
  Eigen::MatrixXf x_;
};

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_OU_NOISE_H_
