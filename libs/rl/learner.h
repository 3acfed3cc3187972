// The learner: the replay plus one update rule (rl::Algorithm, picked by
// LearnerSettings::algorithm from libs/rl/algorithm_registry.h: "ddpg" is the paper's
// Algorithm 1, lines 8-12; "td3" adds TD3's fixes), and the checkpoints of both.
//
// Contract: construction validates the settings, builds the replay ring and the
// algorithm (networks, targets, Adam states, every workspace); throws
// std::invalid_argument for invalid settings (an unknown algorithm names the known ones)
// and std::runtime_error for a replay that does not fit in memory. After the first
// Update() on a thread (which sizes that thread's GEMM packing buffer), Sample() and
// Update() never allocate. Sampling is separate from updating so that hindsight
// relabelling can rewrite a batch in between. An update is all-or-nothing: a non-finite
// loss, gradient or candidate weight leaves every network, target and optimizer state
// exactly as before and is counted in UpdateStats::skipped_updates, so published weights
// are always finite. Same settings (seed included) and same calls give bit-identical
// weights on the same build. Checkpoints hold everything needed to resume bit for bit and
// record the algorithm; loading validates the whole file first (a checkpoint of another
// algorithm is refused, naming both) and changes nothing on failure.
// Single-threaded as seen by the caller; the GEMMs may use settings().threads helper
// threads of the calling thread (nn::SetGemmThreads()) or OpenBLAS threads.
#ifndef SOFTARM_LIBS_RL_LEARNER_H_
#define SOFTARM_LIBS_RL_LEARNER_H_

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "libs/nn/adam.h"
#include "libs/nn/gemm.h"
#include "libs/nn/mlp.h"
#include "libs/rl/algorithm.h"
#include "libs/rl/learner_settings.h"
#include "libs/rl/ou_noise.h"
#include "libs/rl/replay_buffer.h"
#include "libs/rl/rng.h"
#include "libs/rl/transition.h"
#include "libs/util/result.h"
#include "proto/network.pb.h"

namespace softarm::rl {

class Learner {
 public:
  explicit Learner(const LearnerSettings& settings);
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;
  ~Learner();

  // The settings in force (replay capacity possibly shrunk to fit memory).
  const LearnerSettings& settings() const { return settings_; }
  ReplayBuffer& replay() { return *replay_; }
  const ReplayBuffer& replay() const { return *replay_; }
  // The update rule (settings().algorithm).
  const Algorithm& algorithm() const { return *algorithm_; }

  // A batch sized for settings().batch_size, for Sample()/Update().
  Batch MakeBatch() const;
  // Draws settings().batch_size transitions from the replay; false when it is empty.
  bool Sample(Batch* batch);
  // One update of the algorithm on the batch's first batch->size columns (<= batch_size).
  // The GEMM threads (settings().threads) belong to the calling thread: set up by its
  // first update.
  const UpdateStats& Update(const Batch& batch) {
    if (nn::GemmThreads() != settings_.threads) nn::SetGemmThreads(settings_.threads);
    return algorithm_->Update(batch);
  }
  // Sample(), Update(), then prioritized replay's priority update. False when the
  // replay is empty.
  bool Step(Batch* batch);

  // Q1(s, a) - y of the last Update(), one per sample (for priorities and diagnostics).
  std::span<const float> td_errors() const { return algorithm_->td_errors(); }
  const UpdateStats& stats() const { return algorithm_->stats(); }

  const nn::Mlp& actor() const { return algorithm_->actor(); }
  const nn::Mlp& target_actor() const { return algorithm_->target_actor(); }
  int num_critics() const { return algorithm_->num_critics(); }
  const nn::Mlp& critic(int i) const { return algorithm_->critic(i); }
  const nn::Mlp& target_critic(int i) const { return algorithm_->target_critic(i); }
  const nn::Adam& actor_optimizer() const { return algorithm_->actor_optimizer(); }
  const nn::Adam& critic_optimizer(int i) const { return algorithm_->critic_optimizer(i); }
  // The actor as workers and the evaluator receive it.
  proto::Network ActorProto() const;

  // Whole learner state (+ optional exploration noise states) to one file, atomically.
  // Fails with the write's IoError (Internal when the message does not serialize).
  util::Status SaveCheckpoint(const std::string& path,
                              std::span<const OuNoise* const> exploration = {}) const;
  // Restores a SaveCheckpoint() file into a learner built with compatible settings (the
  // same algorithm; a checkpoint from before algorithms were recorded counts as the one
  // its stored settings imply); `exploration` must match what was saved in count and
  // shapes. Nothing changes unless everything validates. Fails with the read's NotFound
  // or IoError, or a BadInput saying what in the file does not fit.
  util::Status LoadCheckpoint(const std::string& path, std::span<OuNoise* const> exploration = {});

 private:
  LearnerSettings settings_;
  std::unique_ptr<ReplayBuffer> replay_;
  std::unique_ptr<Algorithm> algorithm_;
};

// The algorithm a checkpoint without a recorded one was written by, from its
// settings_text (ToText() of the writer's settings): "td3" when any of TD3's fixes was
// on, else "ddpg"; empty when the text says nothing either way. Frozen history: such
// checkpoints predate the registry, when those two were the only update rules, so a new
// algorithm never needs an entry here.
std::string ImpliedAlgorithm(std::string_view settings_text);

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_LEARNER_H_
