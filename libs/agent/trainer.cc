#include "libs/agent/trainer.h"

#include <memory>
#include <stdexcept>

#include "libs/eval/ranking.h"
#include "libs/nn/gemm.h"
#include "libs/policy/policy_controller.h"

namespace softarm::agent {

namespace {

const TrainerSettings& Checked(const TrainerSettings& s) {
  if (auto e = s.Validate()) throw std::invalid_argument(*e);
  return s;
}

}  // namespace

Trainer::Trainer(const TrainerSettings& settings)
    : settings_(Checked(settings)),
      learner_(std::make_unique<rl::Learner>(settings.learner)),
      limiter_(settings.rate_limiter),
      batch_(learner_->MakeBatch()) {
  // Process-wide: the in-process evaluation below runs on the same kernel.
  nn::SetGemmKernel(rl::LearnerGemmKernel(settings_.learner));
  // learner.gemm auto: the first product of each shape measures its kernel (no plan file
  // here: the reference trainer keeps no run folder of its own).
  nn::GemmTuning tuning;
  tuning.enabled = rl::LearnerGemmKernel(settings_.learner) == nn::GemmKernel::kAuto;
  nn::SetGemmTuning(tuning);
  rollout_ = std::make_unique<RolloutActor>(settings_.env, learner_->actor(), settings_.rollout);
  best_actor_ = learner_->actor();
  suite_ = eval::BuildSuite(settings_.env, settings_.eval);
  baseline_report_ = eval::MarkUnreachable(settings_.env, settings_.eval, &suite_);
}

eval::EvalReport Trainer::Evaluate() const {
  return eval::Evaluate(settings_.env, settings_.eval, suite_,
                        policy::PolicyController(learner_->actor()));
}

eval::EvalReport Trainer::Train(const std::function<void(const TrainerProgress&)>& progress) {
  ReplaySink sink(&learner_->replay(), &limiter_);
  const std::int64_t batch = settings_.learner.batch_size;
  const std::int64_t per_step = settings_.rollout.num_envs;
  std::int64_t next_eval = settings_.eval_every_env_steps > 0 ? settings_.eval_every_env_steps
                                                              : settings_.env_step_budget;
  std::int64_t updates_since_sync = 0;
  EpisodeStats window;
  eval::EvalReport last;
  while (rollout_->env_steps() < settings_.env_step_budget) {
    // Act while the limiter lets data in (one step inserts about num_envs transitions,
    // more with hindsight; the limiter's error buffer absorbs the difference).
    if (limiter_.CanInsert(per_step)) rollout_->Step(&sink);
    // Learn while the limiter allows sampling.
    bool updated = false;
    while (limiter_.CanSample(batch)) {
      learner_->Step(&batch_);
      limiter_.Sampled(batch);
      updated = true;
      if (++updates_since_sync >= settings_.policy_sync_updates) {
        rollout_->SetPolicy(learner_->actor(),
                            static_cast<std::uint64_t>(learner_->stats().updates));
        updates_since_sync = 0;
      }
    }
    if (!updated && !limiter_.CanInsert(per_step)) {
      // Cannot happen with a consistent limiter, but never spin.
      throw std::logic_error("rate limiter allows neither inserting nor sampling");
    }
    if (rollout_->env_steps() >= next_eval || rollout_->env_steps() >= settings_.env_step_budget) {
      next_eval += std::max<std::int64_t>(settings_.eval_every_env_steps, 1);
      last = Evaluate();
      // The evaluator's ranking (goal tier, then score), so both keep the same policy.
      if (!have_best_ || eval::Outranks(last, best_report_)) {
        best_report_ = last;
        best_actor_ = learner_->actor();
        have_best_ = true;
      }
      EpisodeStats stats = rollout_->TakeStats();
      if (progress) {
        TrainerProgress p;
        p.env_steps = rollout_->env_steps();
        p.updates = learner_->stats().updates;
        p.episodes = stats;
        p.update = &learner_->stats();
        p.eval = &last;
        p.best_score = best_report_.score;
        progress(p);
      }
      if (settings_.stop_at_paper_bars && last.meets_paper_bars) break;
      if (settings_.stop_at_precision_goal && eval::GoalTier(last) == 2) break;
    }
  }
  return last;
}

}  // namespace softarm::agent
