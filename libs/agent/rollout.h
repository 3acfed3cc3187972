// The acting half of DDPG, without DDS: a batch of environments stepped with the current
// actor plus Ornstein-Uhlenbeck exploration noise, turned into (n-step) transitions, with
// optional hindsight goal relabelling. A rollout worker publishes what this emits; the
// single-process trainer puts it straight into the replay.
//
// Teacher actions (RolloutSettings::teacher_actions): each transition also carries what
// the IK baseline (libs/arm/ik.h) would do in its state, from the lengths and the goal;
// with actuation dynamics, what the compensating controller (libs/env/actuated_ik.h)
// would do from the env's actuation state.
//
// Hindsight ("future" strategy, Andrychowicz et al. 2017): when an episode ends, each of
// its steps is also emitted `relabels_per_step` times with the goal replaced by the tip
// position actually reached at a later step of the same episode; the observation's error
// part is recomputed for that goal and the reward (and success termination) by the
// environment's own reward function. Relabelled copies are one-step transitions.
//
// Contract: single-threaded; no allocation per step after construction (apart from
// what the sink does); deterministic for a seed. Throws std::invalid_argument on bad
// settings or a policy whose shape does not match the environment.
#ifndef SOFTARM_LIBS_AGENT_ROLLOUT_H_
#define SOFTARM_LIBS_AGENT_ROLLOUT_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "libs/arm/ik.h"
#include "libs/config/keys.h"
#include "libs/env/actuated_ik.h"
#include "libs/env/reach_env.h"
#include "libs/nn/mlp.h"
#include "libs/rl/nstep_adder.h"
#include "libs/rl/ou_noise.h"
#include "libs/rl/transition.h"
#include "proto/network.pb.h"

namespace softarm::agent {

struct HindsightSettings {
  // Relabelled copies per step (0 disables hindsight relabelling).
  int relabels_per_step = 0;
};

struct RolloutSettings {
  // Environments stepped together by this actor.
  int num_envs = 16;
  // Seed of the environments, the exploration noise and hindsight's goal choice.
  std::uint64_t seed = 1;
  // Exploration noise added to the actor's output (MATLAB semantics, see ou_noise.h).
  rl::OuNoiseSettings noise = {0.0f, 0.15f, 0.3f, 0.0f, 0.0f, 1.0f, 0.0f};
  // Steps (per env) of uniform random actions before the actor takes over.
  int random_steps = 0;
  // n-step return horizon and discount of the emitted transitions. Not keys of their
  // own: a run takes them from learner.n_step and learner.gamma (one value for both).
  int n_step = 1;
  float gamma = 0.99f;
  HindsightSettings hindsight;
  // Label every transition (hindsight copies too) with the IK baseline's action for its
  // observation, the model-based teacher that learner.teacher_coeff pulls the actor
  // towards. Costs one damped-least-squares solve per transition, on the worker.
  bool teacher_actions = false;
  // Truncate env e's first episode after max_steps (1 - e / num_envs) steps, so that
  // episode ends (and their hindsight copies) come a few per step instead of all envs
  // in one step: a worker then streams steadily instead of standing still while one
  // burst of num_envs x max_steps x relabels transitions drains through its credit.
  bool stagger_episodes = true;

  // nullopt when valid, else the first problem of RolloutSettingsKeys()'s checks, naming
  // the key as mounted in a run ("rollout.<key>", learner.n_step / learner.gamma).
  std::optional<std::string> Validate() const;
};

// The configuration keys of RolloutSettings (mounted as "rollout.*"): each key's range
// and one check of the fields without a key (n_step, gamma, the noise's sample time).
config::Keys<RolloutSettings> RolloutSettingsKeys();

// Episode statistics accumulated since the last TakeStats().
struct EpisodeStats {
  std::int64_t episodes = 0;
  std::int64_t successes = 0;
  double return_sum = 0;
  double final_distance_sum = 0;
  double length_sum = 0;
  double success_rate() const { return episodes ? double(successes) / episodes : 0; }
  double mean_return() const { return episodes ? return_sum / episodes : 0; }
  double mean_final_distance() const { return episodes ? final_distance_sum / episodes : 0; }
  double mean_length() const { return episodes ? length_sum / episodes : 0; }
};

class RolloutActor {
 public:
  RolloutActor(const env::EnvSettings& env_settings, const nn::Mlp& initial_policy,
               const RolloutSettings& settings);

  // Replaces the acting policy's parameters (same architecture required; throws
  // std::invalid_argument otherwise). `version` is what Step() reports as acting.
  void SetPolicy(const nn::Mlp& policy, std::uint64_t version);

  // One step of every env: act, step, emit finished transitions into `sink`, reset
  // finished episodes. Returns the number of transitions emitted.
  int Step(rl::TransitionSink* sink);

  EpisodeStats TakeStats();
  std::int64_t env_steps() const { return env_steps_; }
  std::uint64_t policy_version() const { return policy_version_; }
  const env::BatchedReachEnv& env() const { return env_; }
  const rl::OuNoise& noise() const { return noise_; }

 private:
  // Counts what passes through to the real sink.
  class CountingSink : public rl::TransitionSink {
   public:
    void Add(const rl::TransitionView& t) override {
      ++count;
      inner->Add(t);
    }
    rl::TransitionSink* inner = nullptr;
    int count = 0;
  };

  void Relabel(int env, int length, rl::TransitionSink* sink);
  // The teacher's action at `lengths` towards `goal`, into out[0..6).
  void TeacherAction(const arm::Lengths& lengths, const Eigen::Vector3d& goal, float* out) const;

  env::EnvSettings env_settings_;
  RolloutSettings settings_;
  env::BatchedReachEnv env_;
  nn::Mlp policy_;
  nn::MlpWorkspace workspace_;
  rl::OuNoise noise_;
  rl::NStepAdder adder_;
  rl::Rng rng_;
  std::vector<float> actions_;
  std::vector<float> obs_before_;
  std::vector<double> returns_;
  // Hindsight episode memory, per env: max_steps rows of obs, action, tip before/after.
  std::vector<float> ep_obs_, ep_next_obs_, ep_action_;
  std::vector<double> ep_tip_before_, ep_tip_after_;
  std::vector<double> ep_bound_penalty_;  // env::BoundPenalty after each step
  std::vector<double> ep_lengths_;        // lengths before each step (teacher actions)
  // Per env, the first row of the episode memory in use (a staggered first episode
  // starts at its skipped steps).
  std::vector<int> ep_first_row_;
  std::optional<arm::IkController> teacher_;
  // With actuation dynamics the teacher compensates them; its state per step for
  // hindsight's labels.
  std::optional<env::ActuatedIk> actuated_teacher_;
  std::vector<actuation::ArmActuator> ep_actuators_;
  std::vector<float> teacher_actions_;  // num_envs x 6, this step's labels
  float relabel_teacher_[6] = {};
  std::vector<float> relabel_obs_, relabel_next_;
  EpisodeStats stats_;
  std::int64_t env_steps_ = 0;
  std::int64_t steps_taken_ = 0;
  std::uint64_t policy_version_ = 0;
};

// Builds the actor network of a learner preset's shape (for workers and tests); a
// non-empty anchor_keep makes it zero-anchored (rl::LearnerSettings::actor_anchor_keep).
nn::Mlp MakeActor(int obs_dim, int action_dim, const std::vector<int>& hidden,
                  std::vector<float> anchor_keep = {});

}  // namespace softarm::agent

#endif  // SOFTARM_LIBS_AGENT_ROLLOUT_H_
