// The single-process trainer: environment + learner (DDPG/TD3) in one process, no DDS.
// It is the reference the distributed system must match, and the way tests check
// learning deterministically: the same settings (seed included) give the same weights,
// bit for bit.
//
// Loop: the rollout actor steps its envs and inserts into the replay while the rate
// limiter allows; the learner updates while the limiter allows sampling; the actor picks
// up the learner's weights every policy_sync_updates updates (as a worker would receive
// a broadcast); every eval_every_env_steps the policy is evaluated without noise.
//
// Contract: single-threaded (the GEMMs may use BLAS threads); Train() blocks until the
// budget or the stop condition; throws std::invalid_argument for invalid settings.
#ifndef SOFTARM_LIBS_AGENT_TRAINER_H_
#define SOFTARM_LIBS_AGENT_TRAINER_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "libs/agent/rate_limiter.h"
#include "libs/agent/rollout.h"
#include "libs/agent/trainer_settings.h"
#include "libs/eval/evaluation.h"
#include "libs/rl/learner.h"

namespace softarm::agent {

struct TrainerProgress {
  std::int64_t env_steps = 0;
  std::int64_t updates = 0;
  EpisodeStats episodes;  // since the previous progress report
  const rl::UpdateStats* update = nullptr;
  const eval::EvalReport* eval = nullptr;  // set when this report follows an evaluation
  double best_score = 0;
};

class Trainer {
 public:
  explicit Trainer(const TrainerSettings& settings);

  // Runs until the env-step budget (or the paper's bars, when configured). `progress` is
  // called after each evaluation. Returns the last evaluation.
  eval::EvalReport Train(const std::function<void(const TrainerProgress&)>& progress = {});

  // Evaluates the learner's current actor without noise.
  eval::EvalReport Evaluate() const;
  // The IK baseline's report on the same suite (computed at construction).
  const eval::EvalReport& baseline_report() const { return baseline_report_; }

  const rl::Learner& learner() const { return *learner_; }
  rl::Learner& mutable_learner() { return *learner_; }
  const RolloutActor& rollout() const { return *rollout_; }
  const RateLimiter& rate_limiter() const { return limiter_; }
  // The best evaluation so far by eval::Outranks() (goal tier, then score), and its actor.
  const eval::EvalReport& best_report() const { return best_report_; }
  const nn::Mlp& best_actor() const { return best_actor_; }

 private:
  // Inserts into the replay and counts for the limiter.
  class ReplaySink : public rl::TransitionSink {
   public:
    ReplaySink(rl::ReplayBuffer* replay, RateLimiter* limiter)
        : replay_(replay), limiter_(limiter) {}
    void Add(const rl::TransitionView& t) override {
      replay_->Add(t);
      limiter_->Inserted(1);
    }

   private:
    rl::ReplayBuffer* replay_;
    RateLimiter* limiter_;
  };

  TrainerSettings settings_;
  std::unique_ptr<rl::Learner> learner_;
  std::unique_ptr<RolloutActor> rollout_;
  RateLimiter limiter_;
  rl::Batch batch_;
  eval::EvalReport best_report_;
  // The suite, built and checked against the IK baseline once (its unreachable tasks).
  eval::EvalSuite suite_;
  eval::EvalReport baseline_report_;
  nn::Mlp best_actor_;
  bool have_best_ = false;
};

}  // namespace softarm::agent

#endif  // SOFTARM_LIBS_AGENT_TRAINER_H_
