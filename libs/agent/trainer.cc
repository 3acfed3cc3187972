#include "libs/agent/trainer.h"

#include <memory>
#include <stdexcept>

namespace softarm::agent {

std::optional<std::string> TrainerSettings::Validate() const {
  if (auto e = env.Validate()) return e;
  if (const std::string e = rl::Validate(learner); !e.empty()) return "learner: " + e;
  if (auto e = rollout.Validate()) return e;
  if (auto e = rate_limiter.Validate()) return e;
  if (learner.obs_dim != env::kObsDim || learner.action_dim != env::kActionDim) {
    return "learner.obs_dim/action_dim must match the environment (9, 6)";
  }
  if (policy_sync_updates < 1) return "policy_sync_updates must be >= 1";
  if (env_step_budget < 1) return "env_step_budget must be >= 1";
  if (eval_every_env_steps < 0) return "eval_every_env_steps must be >= 0";
  return std::nullopt;
}

std::optional<TrainerSettings> TrainerPreset(const std::string& name) {
  std::optional<rl::LearnerSettings> learner = rl::Preset(name);
  if (!learner) return std::nullopt;
  TrainerSettings s;
  s.learner = *learner;
  if (name == "paper") {
    // The paper's MDP as written: reward eq. (1), the episode ends on reaching; MATLAB's
    // default OU noise; one update (batch 256) per environment step, as in Algorithm 1.
    s.rollout.num_envs = 16;
    s.rollout.noise = {0.0f, 0.15f, 0.3f, 0.0f, 0.0f, 1.0f, 0.0f};
    s.rate_limiter.samples_per_insert = 256.0;
  } else {
    // "default", chosen by measurement (docs/tuning.md, train-local sweeps): the
    // hold variant (the episode goes on after reaching, so the policy learns to stay),
    // a dense reward scaled so that Q stays O(10), small networks that update fast on
    // one core, gentle noise, and a low replay ratio because env steps are nearly free.
    s.learner.actor_hidden = {128, 128};
    s.learner.critic_hidden = {128, 128};
    // A slow actor and slow targets: the only setting whose every seed (5 of 5) met
    // the paper's bars within 300k env steps in the sweeps (docs/tuning.md).
    s.learner.actor_optimizer.learning_rate = 5e-5f;
    s.learner.critic_optimizer.learning_rate = 1e-3f;
    s.learner.tau = 0.002f;
    s.learner.replay.capacity = 500'000;
    s.env.terminate_on_success = false;
    s.env.reward.success_reward = 1.0;
    s.env.reward.distance_coeff = 0.01;
    s.env.reward.inside_distance_coeff = 0.2;
    s.env.reward.action_coeff = 0.01;
    s.env.reward.axis_coeff = 0.0;
    s.rollout.num_envs = 64;
    s.rollout.noise = {0.0f, 0.15f, 0.1f, 0.0f, 0.0f, 1.0f, 0.0f};
    s.rate_limiter.samples_per_insert = 8.0;
  }
  s.rollout.n_step = s.learner.n_step;
  s.rollout.gamma = s.learner.gamma;
  return s;
}

eval::Controller PolicyController(const nn::Mlp& actor) {
  auto net = std::make_shared<nn::Mlp>(actor);
  auto ws = std::make_shared<nn::MlpWorkspace>();
  return [net, ws](const env::BatchedReachEnv& env, std::span<float> actions) {
    const int n = env.num_envs();
    if (ws->max_batch() < n) *ws = nn::MlpWorkspace(*net, n);
    const nn::ConstMatrixView out =
        net->Forward(nn::ConstMatrixView(env.observations().data(), env::kObsDim, n), ws.get());
    for (int e = 0; e < n; ++e) {
      for (int k = 0; k < env::kActionDim; ++k) {
        actions[static_cast<size_t>(e) * env::kActionDim + k] = out(k, e);
      }
    }
  };
}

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
  rollout_ = std::make_unique<RolloutActor>(settings_.env, learner_->actor(), settings_.rollout);
  best_actor_ = learner_->actor();
}

eval::EvalReport Trainer::Evaluate() const {
  return eval::Evaluate(settings_.env, settings_.eval, PolicyController(learner_->actor()));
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
      if (!have_best_ || last.score > best_report_.score) {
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
    }
  }
  return last;
}

config::Keys<TrainerSettings> TrainerLocalKeys() {
  using S = TrainerSettings;
  config::Keys<S> keys;
  keys.Add("budget_env_steps", &S::env_step_budget, "environment steps, all envs together",
           config::AtLeast<std::int64_t>(1))
      .Add("eval_every_env_steps", &S::eval_every_env_steps,
           "evaluate every this many env steps (0: only at the end)",
           config::AtLeast<std::int64_t>(0))
      .Add("policy_sync_updates", &S::policy_sync_updates,
           "the actor copies the learner's weights every N updates", config::AtLeast(1))
      .Add("stop_at_paper_bars", &S::stop_at_paper_bars,
           "stop once an evaluation meets the paper's bars");
  return keys;
}

}  // namespace softarm::agent
