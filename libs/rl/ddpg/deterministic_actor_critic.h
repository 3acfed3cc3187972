// Deterministic-policy actor-critic updates: DDPG (paper Algorithm 1, lines 8-12) and,
// with its three fixes switched on, TD3 (Fujimoto et al. 2018). Both algorithms'
// registrations (libs/rl/ddpg/ddpg.h, libs/rl/td3/td3.h) build this class; TD3 is DDPG
// plus twin critics, target policy smoothing and a delayed actor, so one implementation
// keeps the two bit-identical where their options agree.
//
// Contract: that of rl::Algorithm (libs/rl/algorithm.h). Construction builds the actor,
// the critic(s), their targets (copies), Adam states and every workspace for
// settings.batch_size; it draws initial weights from stream 0 of settings.seed (actor,
// then each critic) and target noise from stream 2. Update() throws
// std::invalid_argument for a batch whose shape does not match the settings.
#ifndef SOFTARM_LIBS_RL_DDPG_DETERMINISTIC_ACTOR_CRITIC_H_
#define SOFTARM_LIBS_RL_DDPG_DETERMINISTIC_ACTOR_CRITIC_H_

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "libs/nn/adam.h"
#include "libs/nn/mlp.h"
#include "libs/rl/algorithm.h"
#include "libs/rl/learner_settings.h"
#include "libs/rl/rng.h"

namespace softarm::rl {

// What distinguishes TD3 from DDPG; DDPG is {1, 0, *, 1}.
struct ActorCriticOptions {
  // 1, or 2 for twin critics (the target takes their minimum).
  int num_critics = 1;
  // Target policy smoothing: N(0, std) clipped to +-clip, in action units; 0: off.
  float target_noise_std = 0.0f;
  float target_noise_clip = 0.5f;
  // Actor and target updates every actor_delay critic updates.
  int actor_delay = 1;
};

class DeterministicActorCritic : public Algorithm {
 public:
  // `name` is the registration's (it must outlive the object: a literal).
  DeterministicActorCritic(std::string_view name, const LearnerSettings& settings,
                           const ActorCriticOptions& options);
  DeterministicActorCritic(const DeterministicActorCritic&) = delete;
  DeterministicActorCritic& operator=(const DeterministicActorCritic&) = delete;

  std::string_view name() const override { return name_; }
  const UpdateStats& Update(const Batch& batch) override;
  const UpdateStats& stats() const override { return stats_; }
  std::span<const float> td_errors() const override {
    return std::span<const float>(td_.data(), static_cast<std::size_t>(last_batch_));
  }

  const nn::Mlp& actor() const override { return actor_; }
  const nn::Mlp& target_actor() const override { return target_actor_; }
  int num_critics() const override { return static_cast<int>(critics_.size()); }
  const nn::Mlp& critic(int i) const override { return critics_[static_cast<std::size_t>(i)]; }
  const nn::Mlp& target_critic(int i) const override {
    return target_critics_[static_cast<std::size_t>(i)];
  }
  const nn::Adam& actor_optimizer() const override { return actor_adam_; }
  const nn::Adam& critic_optimizer(int i) const override {
    return critic_adam_[static_cast<std::size_t>(i)];
  }

  void SaveState(proto::LearnerState* state) const override;
  util::Status LoadState(const proto::LearnerState& state) override;

 private:
  // Assembles concat(obs, action) columns into `out` ((obs+action) x batch).
  void Concat(const float* obs, const float* action, int batch, float* out) const;
  // Rolls one target network towards its online network by tau.
  void SoftUpdate(const nn::Mlp& online, nn::Mlp* target) const;
  bool StageCritics(const Batch& batch, int b);
  bool ActorStep(const Batch& batch, int b);
  float AddTeacherGradient(const Batch& batch, const nn::ConstMatrixView& action, int b);

  std::string_view name_;
  LearnerSettings settings_;
  ActorCriticOptions options_;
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

#endif  // SOFTARM_LIBS_RL_DDPG_DETERMINISTIC_ACTOR_CRITIC_H_
