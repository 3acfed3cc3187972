// The vocabulary that acting and learning share: one transition as environment code hands
// it over, where transitions go, and the sampled minibatch an algorithm updates on.
//
// Contract: plain data and one interface; nothing here blocks or fails. A Batch
// allocates once, at construction, for its max_batch columns; filling it (the replay's
// Sample()) and reading it (Algorithm::Update()) never allocate.
#ifndef SOFTARM_LIBS_RL_TRANSITION_H_
#define SOFTARM_LIBS_RL_TRANSITION_H_

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace softarm::rl {

// One transition as environment code hands it over; spans are borrowed for the call.
struct TransitionView {
  std::span<const float> obs;
  std::span<const float> action;
  // For an n-step transition: sum_{k<n} gamma^k r_{t+k}.
  float reward = 0.0f;
  // The observation n steps later (the one to bootstrap from).
  std::span<const float> next_obs;
  // True when the episode really ended within these n steps: no bootstrap. A time-limit
  // truncation is NOT terminal.
  bool terminal = false;
  // n, the number of environment steps the transition spans; the target discounts its
  // bootstrap by gamma^steps. 1..255.
  int steps = 1;
  // The model-based teacher's action for `obs` (the IK baseline's, in [-1, 1]), which
  // the actor loss may pull towards (LearnerSettings::teacher_coeff); empty: none.
  std::span<const float> teacher_action;
};

// Where finished transitions go (the replay buffer, or a publisher in a worker).
class TransitionSink {
 public:
  virtual ~TransitionSink() = default;
  virtual void Add(const TransitionView& transition) = 0;
};

// A sampled minibatch, column = sample. Preallocated for max_batch; the first `size`
// columns are valid. Hindsight relabelling may rewrite obs/next_obs/reward/terminal in
// place between Sample() and Learner::Update().
struct Batch {
  Batch() = default;
  Batch(int max_batch, int obs_dim, int action_dim);

  int size = 0;
  Eigen::MatrixXf obs;       // obs_dim x max_batch
  Eigen::MatrixXf action;    // action_dim x max_batch
  Eigen::MatrixXf next_obs;  // obs_dim x max_batch
  Eigen::VectorXf reward;    // max_batch
  // 1 where the transition ended its episode (no bootstrap), else 0.
  Eigen::VectorXf terminal;
  // n of each transition (the bootstrap is discounted by gamma^n).
  Eigen::VectorXf steps;
  // Importance-sampling weights of prioritized replay, normalised to max 1; all 1 for
  // uniform sampling.
  Eigen::VectorXf weight;
  // The teacher's action per sample (action_dim x max_batch) and 1 where the sample
  // has one, else 0 (its column of teacher_action is then zero). Filled only by a
  // replay that stores teacher actions; all 0 otherwise.
  Eigen::MatrixXf teacher_action;
  Eigen::VectorXf has_teacher;
  // Ring slots the samples came from, for UpdatePriorities().
  std::vector<std::int64_t> index;

  int max_batch() const { return static_cast<int>(index.size()); }
};

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_TRANSITION_H_
