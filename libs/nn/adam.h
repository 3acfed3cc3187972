// Adam (Kingma & Ba 2015) with bias correction, over one flat parameter vector.
//
// Contract: a step is staged, then committed. Stage() reads the current moments and
// writes the candidate parameters and moments into spare buffers in one fused pass,
// reporting whether every result is finite; Commit() swaps them in (O(1)) and counts the
// step; Revert() undoes the last Commit() (O(1)), which lets a learner make a two-network
// update all-or-nothing. Nothing allocates after construction. SetState() validates
// sizes and finiteness and leaves the optimizer untouched on failure.
#ifndef SOFTARM_LIBS_NN_ADAM_H_
#define SOFTARM_LIBS_NN_ADAM_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "libs/util/result.h"

namespace softarm::nn {

struct AdamSettings {
  // Step size (the paper: 1e-4 for the actor, 1e-3 for the critic).
  float learning_rate = 1e-3f;
  // Decay of the first-moment (mean) estimate.
  float beta1 = 0.9f;
  // Decay of the second-moment (uncentred variance) estimate.
  float beta2 = 0.999f;
  // Added to sqrt(v_hat) so that parameters with vanishing gradients stay bounded.
  float epsilon = 1e-8f;
  // L2 regularisation added to the gradient (g + weight_decay * p), MATLAB's
  // L2RegularizationFactor; 0 disables it.
  float weight_decay = 0.0f;
};

class Adam {
 public:
  Adam() = default;
  Adam(std::size_t num_params, const AdamSettings& settings);

  // Candidate step: new_params = params - lr * m_hat / (sqrt(v_hat) + eps) with the
  // gradient taken as grad_scale * grads (the caller's gradient clipping). Returns false
  // when any candidate value is non-finite; the current state is untouched either way.
  bool Stage(std::span<const float> params, std::span<const float> grads, float grad_scale,
             std::span<float> new_params);
  // Makes the staged moments current and counts the step.
  void Commit();
  // Undoes the last Commit(); only valid once per Commit().
  void Revert();

  const AdamSettings& settings() const { return settings_; }
  std::size_t size() const { return m_.size(); }
  std::int64_t step() const { return step_; }
  const std::vector<float>& m() const { return m_; }
  const std::vector<float>& v() const { return v_; }

  // Restores a saved state (checkpoints). A BadInput on a size mismatch, a negative
  // step or non-finite moments, leaving the state as it was.
  util::Status SetState(std::int64_t step, std::span<const float> m, std::span<const float> v);

 private:
  AdamSettings settings_;
  std::int64_t step_ = 0;
  std::vector<float> m_, v_;
  std::vector<float> staged_m_, staged_v_;
};

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_ADAM_H_
