#include "libs/agent/trainer_settings.h"

#include "libs/config/loader.h"

namespace softarm::agent {

namespace {

// The rules across the parts of a run: the networks' sizes and the teacher. Mounted with
// the local.* keys, so a run's configuration checks them once too.
std::optional<std::string> CrossFieldProblem(const TrainerSettings& s) {
  const int obs_dim = env::ObservationSize(s.env.observation);
  if (s.learner.obs_dim != obs_dim || s.learner.action_dim != env::kActionDim) {
    return "env.observation: the learner's input and output (" + std::to_string(s.learner.obs_dim) +
           ", " + std::to_string(s.learner.action_dim) + ") must match the layout's (" +
           std::to_string(obs_dim) + ", " + std::to_string(env::kActionDim) +
           "); agent::Derive() sets them";
  }
  return TeacherMismatch(s.learner, s.rollout);
}

}  // namespace

std::optional<std::string> TrainerSettings::Validate() const {
  if (auto e = env.Validate()) return e;
  if (std::string e = rl::Validate(learner); !e.empty()) return e;
  if (auto e = rollout.Validate()) return e;
  if (auto e = rate_limiter.Validate()) return e;
  static const config::Keys<TrainerSettings> keys = TrainerLocalKeys();
  return config::FirstProblem(keys, *this, "local.");
}

std::optional<std::string> TeacherMismatch(const rl::LearnerSettings& learner,
                                           const RolloutSettings& rollout) {
  if (learner.teacher_coeff > 0.0f && !rollout.teacher_actions) {
    return "learner.teacher_coeff " + std::to_string(learner.teacher_coeff) +
           " needs rollout.teacher_actions true (the workers label the transitions; set "
           "learner.teacher_coeff 0 to train without a teacher)";
  }
  return std::nullopt;
}

void Derive(TrainerSettings& s) {
  // One value for both: the rollout's n-step adder and discount are the learner's.
  s.rollout.n_step = s.learner.n_step;
  s.rollout.gamma = s.learner.gamma;
  // An open-loop policy on an arm with actuation dynamics needs the actuation's state
  // to lead the lag and undo the hysteresis: the layout gains the blocks it lacks.
  if (!s.env.actuation.IsIdeal()) {
    for (env::ObsBlock b : {env::ObsBlock::kChamberEstimate, env::ObsBlock::kCommandPending,
                            env::ObsBlock::kHysteresisState, env::ObsBlock::kCommandDirection}) {
      if (env::BlockOffset(s.env.observation, b) < 0) s.env.observation.blocks.push_back(b);
    }
  }
  // The networks' input is the observation layout's size (env.observation).
  s.learner.obs_dim = env::ObservationSize(s.env.observation);
  s.learner.action_dim = env::kActionDim;
  // The anchor keeps the lengths, zeroes the rest.
  s.learner.actor_anchor_keep =
      s.learner.actor_anchor ? env::AnchorKeep(s.env.observation) : std::vector<float>{};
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
    // the paper's bars within 300k env steps in the sweeps (docs/tuning.md). The
    // teacher below raises the actor's rate again.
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
    // With batch_size 128 below: one minibatch per 32 inserts, as 256 at 8 was.
    s.rate_limiter.samples_per_insert = 4.0;
    // The whole workspace (issue 10): targets from the arm's whole length range,
    // episodes from where the last one ended, a share of moving targets, and the
    // observation blocks the ablation in docs/tuning.md kept.
    s.env.task_region.whole_arm = true;
    s.env.start = env::StartMode::kPrevious;
    s.env.motion.moving_fraction = 0.3;
    s.env.motion.max_speed_mm_per_step = 3.0;
    // error_fine (the error again at millimetre resolution) and a shorter horizon
    // (gamma 0.95): each raised the policy's gain on small errors, which is what
    // tracking needs, and together they cut the tracking error at 2 mm/step from 11.8
    // to 1.8 mm at 400k env steps (docs/tuning.md, "Tracking: error_fine and gamma").
    s.env.observation.blocks = {env::ObsBlock::kError, env::ObsBlock::kPreviousAction,
                                env::ObsBlock::kLengths, env::ObsBlock::kTargetVelocity,
                                env::ObsBlock::kErrorFine};
    s.learner.gamma = 0.95f;
    // The whole-workspace suite: 100 held-out targets, 10 sequences of 5, tracking at
    // 0.5 .. 3 mm/step over the standard trajectories and 6 workspace curves.
    s.eval.heldout_count = 100;
    s.eval.sequence_count = 10;
    s.eval.sequence_length = 5;
    s.eval.sequence_hold_steps = 100;
    s.eval.tracking_speeds = {0.5, 1.0, 2.0, 3.0};
    s.eval.workspace_curves = 6;
    s.stop_at_precision_goal = true;
    // Wider networks (the policy must invert the arm's Jacobian over every pose, not
    // around one) and hindsight relabelling (2 relabelled goals per step): together the
    // best of the whole-workspace runs at 800k env steps (docs/tuning.md, "Whole
    // workspace").
    s.learner.actor_hidden = {256, 256};
    s.learner.critic_hidden = {256, 256};
    s.rollout.hindsight.relabels_per_step = 2;
    // The zero-anchored actor: no action at zero error with a still target, exactly, so
    // a converged arm has no steady-state bias (docs/tuning.md, "Zero-anchored actor").
    s.learner.actor_anchor = true;
    // Half the minibatch at half the samples per insert (above): the same env steps per
    // update at half the learner's work, and the learner bounds `softarm train` on 2
    // cores. Time to the precision goal did not separate from 256 within the spread of
    // 6 runs (docs/tuning.md, "Batch 128").
    s.learner.batch_size = 128;
    // Lengths kept off their bounds: the worst tracking errors came from a policy
    // pinned at a bound, where a redundant arm loses a direction of control. With it, 4
    // of 5 runs met the precision goal within the budget (405-527 s), against 3 of 5
    // without: weak evidence, and a policy can still hold a target at a bound
    // (docs/tuning.md, "Where the tracking maximum comes from").
    s.env.reward.bound_coeff = 0.1;
    s.env.reward.bound_margin_mm = 5.0;
    // The model-based teacher: every transition carries the IK baseline's action for
    // its state, and the actor loss adds |mu(s) - a_ik|^2 (DDPG from demonstrations).
    // With a dense target the actor can learn 20x faster (lr 1e-3): 6 of 6 runs met
    // the precision goal, in 74-122 s, against 4 of 5 in 405-527 s without the teacher
    // (docs/tuning.md, "A model-based teacher").
    s.rollout.teacher_actions = true;
    s.learner.teacher_coeff = 1.0f;
    s.learner.actor_optimizer.learning_rate = 1e-3f;
    // bf16 GEMM inputs where the CPU has AVX512_BF16 (fp32 elsewhere): on a Zen 5 the
    // precision goal came after a median 39.5 s against 49.5 s in fp32, every one of 5
    // seeds sooner than every fp32 one, with as many updates (docs/benchmarks.md, "The
    // learner on an AVX-512 CPU").
    s.learner.precision = "auto";
  }
  Derive(s);
  return s;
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
           "stop once an evaluation meets the paper's bars")
      .Add("stop_at_precision_goal", &S::stop_at_precision_goal,
           "stop once an evaluation meets the precision goal")
      .AddCheck(CrossFieldProblem);
  return keys;
}

}  // namespace softarm::agent
