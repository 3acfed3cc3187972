// The DDPG learner (paper Algorithm 1, lines 8-12) with optional TD3 fixes.
//
// Contract: construction builds the actor, critic(s), their targets (copies), Adam
// states, the replay ring and every workspace; throws std::invalid_argument for invalid
// settings and std::runtime_error for a replay that does not fit in memory. After the
// first Update() on a thread (which sizes that thread's GEMM packing buffer), Sample()
// and Update() never allocate. Sampling is separate from updating so that
// hindsight relabelling can rewrite a batch in between. An update is all-or-nothing:
// a non-finite loss, gradient or candidate weight leaves every network, target and
// optimizer state exactly as before and is counted in UpdateStats::skipped_updates, so
// published weights are always finite. Same settings (seed included) and same calls give
// bit-identical weights on the same build. Checkpoints hold everything needed to resume
// bit for bit; loading validates the whole file first and changes nothing on failure.
// Single-threaded; the GEMMs may use OpenBLAS threads (see nn::SetBlasThreads()).
#ifndef SOFTARM_LIBS_RL_LEARNER_H_
#define SOFTARM_LIBS_RL_LEARNER_H_

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "libs/nn/adam.h"
#include "libs/nn/mlp.h"
#include "libs/rl/learner_settings.h"
#include "libs/rl/ou_noise.h"
#include "libs/rl/replay_buffer.h"
#include "libs/rl/rng.h"
#include "proto/network.pb.h"

namespace softarm::rl {

struct UpdateStats {
  // Mean (importance-weighted) TD regression loss over the critics, this update.
  float critic_loss = 0.0f;
  // -mean Q(s, mu(s)) of the last actor step (kept across delayed steps).
  float actor_loss = 0.0f;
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

class Learner {
 public:
  explicit Learner(const LearnerSettings& settings);
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  // The settings in force (replay capacity possibly shrunk to fit memory).
  const LearnerSettings& settings() const { return settings_; }
  ReplayBuffer& replay() { return *replay_; }
  const ReplayBuffer& replay() const { return *replay_; }

  // A batch sized for settings().batch_size, for Sample()/Update().
  Batch MakeBatch() const;
  // Draws settings().batch_size transitions from the replay; false when it is empty.
  bool Sample(Batch* batch);
  // One DDPG/TD3 update on the batch's first batch->size columns (<= batch_size).
  const UpdateStats& Update(const Batch& batch);
  // Sample(), Update(), then prioritized replay's priority update. False when the
  // replay is empty.
  bool Step(Batch* batch);

  // Q1(s, a) - y of the last Update(), one per sample (for priorities and diagnostics).
  std::span<const float> td_errors() const {
    return std::span<const float>(td_.data(), static_cast<std::size_t>(last_batch_));
  }
  const UpdateStats& stats() const { return stats_; }

  const nn::Mlp& actor() const { return actor_; }
  const nn::Mlp& target_actor() const { return target_actor_; }
  int num_critics() const { return static_cast<int>(critics_.size()); }
  const nn::Mlp& critic(int i) const { return critics_[static_cast<std::size_t>(i)]; }
  const nn::Mlp& target_critic(int i) const { return target_critics_[static_cast<std::size_t>(i)]; }
  const nn::Adam& actor_optimizer() const { return actor_adam_; }
  const nn::Adam& critic_optimizer(int i) const {
    return critic_adam_[static_cast<std::size_t>(i)];
  }
  // The actor as workers and the evaluator receive it.
  proto::Network ActorProto() const;

  // Whole learner state (+ optional exploration noise states) to one file, atomically.
  bool SaveCheckpoint(const std::string& path, std::string* error,
                      std::span<const OuNoise* const> exploration = {}) const;
  // Restores a SaveCheckpoint() file into a learner built with compatible settings;
  // `exploration` must match what was saved in count and shapes. Nothing changes unless
  // everything validates.
  bool LoadCheckpoint(const std::string& path, std::string* error,
                      std::span<OuNoise* const> exploration = {});

 private:
  // Assembles concat(obs, action) columns into `out` ((obs+action) x batch).
  void Concat(const float* obs, const float* action, int batch, float* out) const;
  // Rolls one target network towards its online network by tau.
  void SoftUpdate(const nn::Mlp& online, nn::Mlp* target) const;
  bool StageCritics(const Batch& batch, int b);
  bool ActorStep(const Batch& batch, int b);

  LearnerSettings settings_;
  std::unique_ptr<ReplayBuffer> replay_;
  Rng target_noise_rng_;

  nn::Mlp actor_, target_actor_;
  std::vector<nn::Mlp> critics_, target_critics_;
  nn::Adam actor_adam_;
  std::vector<nn::Adam> critic_adam_;

  nn::MlpWorkspace actor_ws_, target_actor_ws_;
  std::vector<nn::MlpWorkspace> critic_ws_, target_critic_ws_;

  // Scratch, all sized for batch_size at construction.
  std::vector<float> critic_in_, target_in_, actor_critic_in_;
  std::vector<float> y_, td_, dq_, da_, min_q_;
  std::vector<float> actor_grad_, actor_staged_;
  std::vector<std::vector<float>> critic_grad_, critic_staged_;
  std::vector<float> gamma_pow_;  // gamma^n for n = 0..255

  UpdateStats stats_;
  int last_batch_ = 0;
};

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_LEARNER_H_
