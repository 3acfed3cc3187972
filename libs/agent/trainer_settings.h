// The root settings of a training run: environment, learner, acting, rate limiting and
// evaluation, shared by the single-process trainer and the distributed services, and the
// named presets that fill them.
//
// Contract: plain data. Validate() returns nullopt for usable settings, else the first
// problem naming a configuration key (the rules are the keys': each part's, then
// TrainerLocalKeys()'s); TrainerPreset() returns nullopt for an unknown name. Derive()
// fills the fields that follow from others. Nothing blocks.
#ifndef SOFTARM_LIBS_AGENT_TRAINER_SETTINGS_H_
#define SOFTARM_LIBS_AGENT_TRAINER_SETTINGS_H_

#include <cstdint>
#include <optional>
#include <string>

#include "libs/agent/rate_limiter.h"
#include "libs/agent/rollout.h"
#include "libs/env/env_settings.h"
#include "libs/eval/evaluation.h"
#include "libs/rl/learner_settings.h"

namespace softarm::agent {

struct TrainerSettings {
  // Environment (arm, reward, task region, episode length).
  env::EnvSettings env;
  // Learner: algorithm (DDPG/TD3), networks, optimisers, replay, seed.
  rl::LearnerSettings learner;
  // Acting: envs, exploration noise, n-step, hindsight.
  RolloutSettings rollout;
  // Samples-per-insert rate limiting between acting and learning.
  RateLimiterSettings rate_limiter;
  // The actor copies the learner's weights after this many updates.
  int policy_sync_updates = 50;
  // Stop after this many environment steps (all envs together).
  std::int64_t env_step_budget = 200000;
  // Evaluate every this many env steps (0: only at the end).
  std::int64_t eval_every_env_steps = 20000;
  // Evaluation suite.
  eval::EvalSettings eval;
  // Stop early once an evaluation meets the paper's bars / the precision goal.
  bool stop_at_paper_bars = false;
  bool stop_at_precision_goal = false;

  std::optional<std::string> Validate() const;
};

// Sets the fields that follow from others and have no key: rollout.n_step and gamma
// (the learner's), learner.obs_dim and action_dim (the observation layout's) and
// learner.actor_anchor_keep (the layout's anchor mask, when actor_anchor). The one place
// they are computed: TrainerPreset() and services::LoadRunConfig() call it after their
// last change; code that edits those inputs afterwards calls it again.
void Derive(TrainerSettings& settings);

// The problem when the learner wants teacher actions (learner.teacher_coeff > 0) that
// the rollout does not produce (rollout.teacher_actions off), else nullopt.
std::optional<std::string> TeacherMismatch(const rl::LearnerSettings& learner,
                                           const RolloutSettings& rollout);

// Settings for a named preset ("default" or "paper"), with env, rollout and limiter
// chosen to match; nullopt for an unknown name.
std::optional<TrainerSettings> TrainerPreset(const std::string& name);

// The keys of what only the in-process trainer (`softarm train-local`) uses, mounted as
// "local.*": budget, evaluation period, policy sync, early stop. The env, learner,
// rollout, rate and evaluator keys are mounted by the caller, as for the services. Its
// one cross-field check (network sizes against env.observation, the teacher) is the
// run's too.
config::Keys<TrainerSettings> TrainerLocalKeys();

}  // namespace softarm::agent

#endif  // SOFTARM_LIBS_AGENT_TRAINER_SETTINGS_H_
