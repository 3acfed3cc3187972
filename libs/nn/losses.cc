#include "libs/nn/losses.h"

namespace softarm::nn {

float WeightedMseLoss(const float* pred, const float* target, const float* weights, int n,
                      float* grad) {
  // Accumulate in double: with Q near 500 the squared errors span many magnitudes.
  double sum = 0.0;
  const float inv_n = 1.0f / static_cast<float>(n);
  for (int i = 0; i < n; ++i) {
    const float w = weights != nullptr ? weights[i] : 1.0f;
    const float e = pred[i] - target[i];
    sum += static_cast<double>(w) * e * e;
    grad[i] = 2.0f * w * e * inv_n;
  }
  return static_cast<float>(sum / n);
}

float NegativeMeanLoss(const float* q, int n, float* grad) {
  double sum = 0.0;
  const float g = -1.0f / static_cast<float>(n);
  for (int i = 0; i < n; ++i) {
    sum += q[i];
    grad[i] = g;
  }
  return static_cast<float>(-sum / n);
}

}  // namespace softarm::nn
