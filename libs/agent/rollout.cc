#include "libs/agent/rollout.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "libs/config/loader.h"
#include "libs/env/reward.h"

namespace softarm::agent {

namespace {

// The rules on fields that are not keys of their own: n_step and gamma come from the
// learner's keys in a run, the noise's sample time is fixed.
std::optional<std::string> CrossFieldProblem(const RolloutSettings& s) {
  if (s.n_step < 1 || s.n_step > 255) {
    return "learner.n_step must be in [1, 255] (the rollout's n-step adder), got " +
           std::to_string(s.n_step);
  }
  if (!(s.gamma > 0 && s.gamma <= 1)) {
    return "learner.gamma must be in (0, 1] for the rollout's n-step adder, got " +
           config::FormatFloat(s.gamma);
  }
  if (!(s.noise.sample_time > 0)) {
    return "rollout: the exploration noise's sample time must be > 0, got " +
           config::FormatFloat(s.noise.sample_time);
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> RolloutSettings::Validate() const {
  // The ranges live on the keys; settings built in code pass the same ones.
  static const config::Keys<RolloutSettings> keys = RolloutSettingsKeys();
  return config::FirstProblem(keys, *this, "rollout.");
}

nn::Mlp MakeActor(int obs_dim, int action_dim, const std::vector<int>& hidden,
                  std::vector<float> anchor_keep) {
  nn::MlpSpec spec;
  spec.input_size = obs_dim;
  spec.hidden = hidden;
  spec.output_size = action_dim;
  spec.output_activation = nn::Activation::kTanh;
  spec.output_scale.assign(action_dim, 1.0f);
  spec.output_bias.assign(action_dim, 0.0f);
  spec.anchor_keep = std::move(anchor_keep);
  return nn::Mlp(spec);
}

namespace {

const RolloutSettings& Checked(const RolloutSettings& s) {
  if (auto error = s.Validate()) throw std::invalid_argument(*error);
  return s;
}

}  // namespace

RolloutActor::RolloutActor(const env::EnvSettings& env_settings, const nn::Mlp& initial_policy,
                           const RolloutSettings& settings)
    : env_settings_(env_settings),
      settings_(Checked(settings)),
      env_(env_settings, settings.num_envs, rl::DeriveSeed(settings.seed, 101)),
      policy_(initial_policy),
      workspace_(policy_, settings.num_envs),
      noise_(settings.noise, settings.num_envs, env::kActionDim,
             rl::DeriveSeed(settings.seed, 102)),
      adder_(settings.num_envs, settings.n_step, settings.gamma,
             env::ObservationSize(env_settings.observation), env::kActionDim),
      rng_(rl::DeriveSeed(settings.seed, 103)),
      actions_(static_cast<size_t>(settings.num_envs) * env::kActionDim),
      obs_before_(static_cast<size_t>(settings.num_envs) * env_.obs_dim()),
      returns_(settings.num_envs, 0.0) {
  if (policy_.input_size() != env_.obs_dim() || policy_.output_size() != env::kActionDim) {
    throw std::invalid_argument("policy must map " + std::to_string(env_.obs_dim()) +
                                " observations to 6 actions");
  }
  if (settings_.hindsight.relabels_per_step > 0) {
    const size_t rows = static_cast<size_t>(settings.num_envs) * env_settings.max_steps;
    ep_obs_.resize(rows * env_.obs_dim());
    ep_next_obs_.resize(rows * env_.obs_dim());
    ep_action_.resize(rows * env::kActionDim);
    ep_tip_before_.resize(rows * 3);
    ep_tip_after_.resize(rows * 3);
    ep_bound_penalty_.resize(rows);
    relabel_obs_.resize(env_.obs_dim());
    relabel_next_.resize(env_.obs_dim());
    if (settings_.teacher_actions) {
      if (env_.ideal_actuation()) {
        ep_lengths_.resize(rows * env::kActionDim);
      } else {
        ep_actuators_.assign(rows, env_.actuator(0));
      }
    }
  }
  ep_first_row_.assign(settings.num_envs, 0);
  if (settings_.stagger_episodes && settings.num_envs > 1) {
    for (int e = 1; e < settings.num_envs; ++e) {
      const int skip = static_cast<int>(static_cast<std::int64_t>(e) * env_settings.max_steps /
                                        settings.num_envs);
      env_.SkipSteps(e, skip);
      ep_first_row_[e] = skip;
    }
  }
  if (settings_.teacher_actions) {
    teacher_.emplace(env_.model(), env_settings.max_increment_mm);
    if (!env_.ideal_actuation()) actuated_teacher_.emplace(env_.model(), env_settings);
    teacher_actions_.resize(static_cast<size_t>(settings.num_envs) * env::kActionDim);
  }
}

void RolloutActor::TeacherAction(const arm::Lengths& lengths, const Eigen::Vector3d& goal,
                                 float* out) const {
  const arm::Lengths action = teacher_->Action(lengths, goal);
  for (int k = 0; k < env::kActionDim; ++k) out[k] = static_cast<float>(action[k]);
}

void RolloutActor::SetPolicy(const nn::Mlp& policy, std::uint64_t version) {
  if (!policy.SameArchitecture(policy_)) {
    throw std::invalid_argument("RolloutActor::SetPolicy: architecture differs from the actor's");
  }
  std::copy(policy.params().begin(), policy.params().end(), policy_.mutable_params().begin());
  policy_version_ = version;
}

int RolloutActor::Step(rl::TransitionSink* sink) {
  const int n = env_.num_envs();
  const bool hindsight = settings_.hindsight.relabels_per_step > 0;
  // The observations are row-major num_envs x dim, which is dim x num_envs column-major:
  // exactly the network's input layout.
  const std::span<const float> obs = env_.observations();
  const size_t dim = env_.obs_dim();
  if (steps_taken_ < settings_.random_steps) {
    for (float& a : actions_) a = static_cast<float>(rng_.Uniform01() * 2.0 - 1.0);
  } else {
    const nn::ConstMatrixView mu =
        policy_.Forward(nn::ConstMatrixView(obs.data(), static_cast<int>(dim), n), &workspace_);
    const Eigen::MatrixXf& noise = noise_.Sample();
    for (int e = 0; e < n; ++e) {
      for (int k = 0; k < env::kActionDim; ++k) {
        actions_[static_cast<size_t>(e) * env::kActionDim + k] =
            std::clamp(mu(k, e) + noise(k, e), -1.0f, 1.0f);
      }
    }
  }
  ++steps_taken_;
  const int max_steps = env_settings_.max_steps;
  if (actuated_teacher_) {
    for (int e = 0; e < n; ++e) {
      actuated_teacher_->CompensatingAction(
          env_.actuator(e), env_.target(e),
          &teacher_actions_[static_cast<size_t>(e) * env::kActionDim]);
      if (hindsight) {
        ep_actuators_[static_cast<size_t>(e) * max_steps + env_.step_count(e)] = env_.actuator(e);
      }
    }
  } else if (teacher_) {
    for (int e = 0; e < n; ++e) {
      const arm::Lengths lengths = env_.lengths(e);
      TeacherAction(lengths, env_.target(e),
                    &teacher_actions_[static_cast<size_t>(e) * env::kActionDim]);
      // Hindsight labels its copies later, from the lengths of each step.
      if (hindsight) {
        const size_t row = static_cast<size_t>(e) * max_steps + env_.step_count(e);
        std::copy_n(lengths.data(), env::kActionDim, &ep_lengths_[row * env::kActionDim]);
      }
    }
  }

  if (hindsight) {
    for (int e = 0; e < n; ++e) {
      const size_t row = static_cast<size_t>(e) * max_steps + env_.step_count(e);
      std::copy_n(&obs[static_cast<size_t>(e) * dim], dim, &ep_obs_[row * dim]);
      std::copy_n(&actions_[static_cast<size_t>(e) * env::kActionDim], env::kActionDim,
                  &ep_action_[row * env::kActionDim]);
      const Eigen::Vector3d tip = env_.tip(e);
      std::copy_n(tip.data(), 3, &ep_tip_before_[row * 3]);
    }
  }
  // Step() overwrites the observations; the adder needs s_t afterwards.
  std::copy(obs.begin(), obs.end(), obs_before_.begin());

  env_.Step(actions_);
  env_steps_ += n;

  CountingSink counter;
  counter.inner = sink;
  const std::span<const float> next = env_.next_observations();
  for (int e = 0; e < n; ++e) {
    const bool terminated = env_.terminated()[e];
    const bool truncated = env_.truncated()[e];
    returns_[e] += env_.rewards()[e];
    adder_.Add(
        e, std::span(&obs_before_[static_cast<size_t>(e) * dim], dim),
        std::span(&actions_[static_cast<size_t>(e) * env::kActionDim], env::kActionDim),
        env_.rewards()[e], next.subspan(static_cast<size_t>(e) * dim, dim), terminated, truncated,
        &counter,
        teacher_ ? std::span<const float>(
                       &teacher_actions_[static_cast<size_t>(e) * env::kActionDim], env::kActionDim)
                 : std::span<const float>());
    if (hindsight) {
      const size_t row = static_cast<size_t>(e) * max_steps + env_.step_count(e) - 1;
      std::copy_n(&next[static_cast<size_t>(e) * dim], dim, &ep_next_obs_[row * dim]);
      const Eigen::Vector3d tip = env_.tip(e);
      std::copy_n(tip.data(), 3, &ep_tip_after_[row * 3]);
      const arm::Lengths lengths = env_.lengths(e);
      ep_bound_penalty_[row] =
          env::BoundPenalty(env_settings_.reward, lengths.data(), env_settings_.arm.min_length_mm,
                            env_settings_.arm.max_length_mm);
    }
    if (terminated || truncated) {
      ++stats_.episodes;
      stats_.successes +=
          terminated || env_.distances()[e] <= env_settings_.reward.success_threshold_mm;
      stats_.return_sum += returns_[e];
      stats_.final_distance_sum += env_.distances()[e];
      stats_.length_sum += env_.step_count(e) - ep_first_row_[e];
      returns_[e] = 0;
      if (hindsight) Relabel(e, env_.step_count(e), &counter);
      ep_first_row_[e] = 0;
      noise_.Reset(e);
    }
  }
  env_.ResetFinished();
  return counter.count;
}

void RolloutActor::Relabel(int e, int length, rl::TransitionSink* sink) {
  const size_t base = static_cast<size_t>(e) * env_settings_.max_steps;
  const env::ObservationLayout& layout = env_settings_.observation;
  const double inc = env_settings_.CommandStepMm();
  const size_t dim = env_.obs_dim();
  for (int t = ep_first_row_[e]; t < length; ++t) {
    const size_t row = base + t;
    const float* obs = &ep_obs_[row * dim];
    const float* next_obs = &ep_next_obs_[row * dim];
    const float* action = &ep_action_[row * env::kActionDim];
    double action_mm[env::kActionDim];
    for (int k = 0; k < env::kActionDim; ++k) action_mm[k] = action[k] * inc;
    for (int r = 0; r < settings_.hindsight.relabels_per_step; ++r) {
      // A goal the arm actually reached at step t..length-1 of this episode.
      const int future =
          t + static_cast<int>(rng_.UniformInt(static_cast<std::uint64_t>(length - t)));
      const double* goal = &ep_tip_after_[(base + future) * 3];
      const double* before = &ep_tip_before_[row * 3];
      const double* after = &ep_tip_after_[row * 3];
      // Only the error blocks and the target velocity depend on the goal (a relabelled
      // goal is a fixed point); every other block is the observation as it was.
      std::copy_n(obs, dim, relabel_obs_.begin());
      std::copy_n(next_obs, dim, relabel_next_.begin());
      double err_before[3];
      double err[3];
      for (int k = 0; k < 3; ++k) {
        err_before[k] = goal[k] - before[k];
        err[k] = goal[k] - after[k];
      }
      env::RewriteGoalBlocks(layout, err_before, relabel_obs_.data());
      env::RewriteGoalBlocks(layout, err, relabel_next_.data());
      const env::RewardResult reward =
          env::ComputeReward(env_settings_.reward, err[0], err[1], err[2], action_mm);
      rl::TransitionView view;
      view.obs = relabel_obs_;
      view.action = std::span(action, env::kActionDim);
      view.reward = static_cast<float>(reward.reward - ep_bound_penalty_[row]);
      view.next_obs = relabel_next_;
      view.terminal = reward.success && env_settings_.terminate_on_success;
      view.steps = 1;
      if (actuated_teacher_) {
        actuated_teacher_->CompensatingAction(
            ep_actuators_[row], Eigen::Vector3d(goal[0], goal[1], goal[2]), relabel_teacher_);
        view.teacher_action = std::span<const float>(relabel_teacher_, env::kActionDim);
      } else if (teacher_) {
        const arm::Lengths lengths =
            Eigen::Map<const arm::Lengths>(&ep_lengths_[row * env::kActionDim]);
        TeacherAction(lengths, Eigen::Vector3d(goal[0], goal[1], goal[2]), relabel_teacher_);
        view.teacher_action = std::span<const float>(relabel_teacher_, env::kActionDim);
      }
      sink->Add(view);
    }
  }
}

EpisodeStats RolloutActor::TakeStats() {
  EpisodeStats out = stats_;
  stats_ = EpisodeStats();
  return out;
}

config::Keys<RolloutSettings> RolloutSettingsKeys() {
  using S = RolloutSettings;
  config::Keys<S> keys;
  keys.Add("num_envs", &S::num_envs, "environments per worker", config::InRange(1, 65536))
      .Add("seed", &S::seed, "base seed of the environments and the exploration noise")
      .Add(
          "noise_std", [](S& s) -> float& { return s.noise.standard_deviation; },
          "OU exploration standard deviation", config::AtLeast(0.0f))
      .Add(
          "noise_theta", [](S& s) -> float& { return s.noise.mean_attraction_constant; },
          "OU mean attraction constant", config::AtLeast(0.0f))
      .Add(
          "noise_decay", [](S& s) -> float& { return s.noise.standard_deviation_decay_rate; },
          "OU standard deviation decay rate per step", config::InRange(0.0f, 1.0f))
      .Add(
          "noise_min", [](S& s) -> float& { return s.noise.standard_deviation_min; },
          "OU standard deviation floor", config::AtLeast(0.0f))
      .Add("random_steps", &S::random_steps, "uniform random steps per env before the actor acts",
           config::AtLeast(0))
      .Add(
          "her", [](S& s) -> int& { return s.hindsight.relabels_per_step; },
          "hindsight relabels per step (0: off)", config::InRange(0, 16))
      .Add("teacher_actions", &S::teacher_actions,
           "label every transition with the IK baseline's action (learner.teacher_coeff)")
      .Add("stagger_episodes", &S::stagger_episodes,
           "end the envs' first episodes at staggered steps, so that episode ends (and "
           "their hindsight copies) stream steadily instead of in one burst")
      .AddCheck(CrossFieldProblem);
  return keys;
}

}  // namespace softarm::agent
