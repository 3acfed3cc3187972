// The two DDPG losses with their gradients w.r.t. the network output.
//
// Contract: pure functions over n contiguous floats; grad receives dL/dprediction
// (overwritten). No allocation, no failure: non-finite inputs give non-finite losses,
// which callers test for.
#ifndef SOFTARM_LIBS_NN_LOSSES_H_
#define SOFTARM_LIBS_NN_LOSSES_H_

namespace softarm::nn {

// L = (1/n) sum_i w_i (pred_i - target_i)^2, the critic's regression loss; weights may be
// null (all 1) and carry prioritized replay's importance weights otherwise.
float WeightedMseLoss(const float* pred, const float* target, const float* weights, int n,
                      float* grad);

// L = -(1/n) sum_i q_i, the actor's loss (ascend the critic's value).
float NegativeMeanLoss(const float* q, int n, float* grad);

}  // namespace softarm::nn

#endif  // SOFTARM_LIBS_NN_LOSSES_H_
