// The algorithm seam: what the learner (libs/rl/learner.h) asks of an off-policy
// actor-critic update rule, so that DDPG, TD3 and later ones plug in behind one facade.
//
// Contract: an Algorithm is built by its registration (libs/rl/algorithm_registry.h) from
// settings that passed Validate(), and owns its networks, optimizers, random streams and
// scratch; it never touches the replay (the learner samples, and feeds priorities back
// from td_errors()). Update() on a thread that updated before never allocates (the first
// call sizes that thread's GEMM packing buffer) and is all-or-nothing: a non-finite loss,
// gradient or candidate weight leaves every network, target and optimizer exactly as
// before and is counted in UpdateStats::skipped_updates. Same settings (seed included) and
// same calls give bit-identical weights on the same build. SaveState() writes everything
// needed to resume bit for bit; LoadState() validates the whole state first and changes
// nothing on failure. Single-threaded; nothing blocks except the GEMMs' BLAS threads.
//
// Random streams: algorithms derive theirs with DeriveSeed(settings.seed, stream);
// stream kReplaySeedStream is the replay's, every other number is the algorithm's.
#ifndef SOFTARM_LIBS_RL_ALGORITHM_H_
#define SOFTARM_LIBS_RL_ALGORITHM_H_

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "libs/nn/adam.h"
#include "libs/nn/mlp.h"
#include "libs/rl/transition.h"
#include "libs/util/result.h"

namespace softarm::proto {
class LearnerState;
}

namespace softarm::rl {

// The replay's stream of DeriveSeed(); fixed forever so old seeds keep their meaning.
inline constexpr std::uint64_t kReplaySeedStream = 1;

struct UpdateStats {
  // Mean (importance-weighted) TD regression loss over the critics, this update.
  float critic_loss = 0.0f;
  // -mean Q(s, mu(s)) of the last actor step (kept across delayed steps).
  float actor_loss = 0.0f;
  // Mean |mu(s) - teacher action|^2 over the labelled samples of the last actor step
  // (0 without LearnerSettings::teacher_coeff).
  float teacher_loss = 0.0f;
  // Mean Q1(s, a) of the batch before the step.
  float mean_q = 0.0f;
  // Mean bootstrap target y.
  float mean_target = 0.0f;
  // Global L2 norms of the raw (unclipped) gradients; the critic value is the largest
  // over the critics.
  float critic_grad_norm = 0.0f;
  float actor_grad_norm = 0.0f;
  // This update was refused for a non-finite value; nothing changed.
  bool skipped = false;
  // This update included an actor step and a target update.
  bool actor_updated = false;
  // Totals since construction (restored by checkpoints).
  std::int64_t updates = 0;
  std::int64_t actor_updates = 0;
  std::int64_t skipped_updates = 0;
};

class Algorithm {
 public:
  virtual ~Algorithm() = default;

  // The registered name ("ddpg", "td3"), recorded in checkpoints.
  virtual std::string_view name() const = 0;

  // One update on the batch's first batch.size columns (<= the settings' batch_size).
  virtual const UpdateStats& Update(const Batch& batch) = 0;
  virtual const UpdateStats& stats() const = 0;
  // Q1(s, a) - y of the last Update(), one per sample (priorities, diagnostics).
  virtual std::span<const float> td_errors() const = 0;

  // The policy that workers and the evaluator run.
  virtual const nn::Mlp& actor() const = 0;
  // Introspection for tests and diagnostics. An algorithm without a target actor
  // returns its actor; num_critics() may be 0 for one without critics.
  virtual const nn::Mlp& target_actor() const = 0;
  virtual int num_critics() const = 0;
  virtual const nn::Mlp& critic(int i) const = 0;
  virtual const nn::Mlp& target_critic(int i) const = 0;
  virtual const nn::Adam& actor_optimizer() const = 0;
  virtual const nn::Adam& critic_optimizer(int i) const = 0;

  // Checkpoints. The learner fills the state's dims, settings text and algorithm name;
  // an algorithm fills the rest: the shared fields that describe it (actor, critics,
  // optimizers, counters, random streams) and, for state they cannot hold, its own
  // message in algorithm_state. LoadState() gets a state recorded under this
  // algorithm's name with matching dims.
  virtual void SaveState(proto::LearnerState* state) const = 0;
  // A BadInput saying what does not fit; nothing changes then.
  virtual util::Status LoadState(const proto::LearnerState& state) = 0;
};

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_ALGORITHM_H_
