// `softarm train-local`: the single-process reference trainer (environment + DDPG in one
// process, no DDS). Deterministic for a seed; used to tune presets and by the tests.
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>

#include "libs/agent/trainer.h"
#include "libs/nn/gemm.h"
#include "libs/util/atomic_file.h"
#include "libs/util/flags.h"
#include "libs/wire/network_codec.h"
#include "libs/wire/policy_file.h"
#include "services/cli/commands.h"

namespace softarm::cli {
namespace {

void OuNoiseFlags(const util::Flags& flags, rl::OuNoiseSettings* n) {
  n->standard_deviation = static_cast<float>(flags.GetDouble("noise-std", n->standard_deviation));
  n->standard_deviation_decay_rate =
      static_cast<float>(flags.GetDouble("noise-decay", n->standard_deviation_decay_rate));
  n->standard_deviation_min =
      static_cast<float>(flags.GetDouble("noise-min", n->standard_deviation_min));
  n->mean_attraction_constant =
      static_cast<float>(flags.GetDouble("noise-theta", n->mean_attraction_constant));
}

}  // namespace

int RunTrainLocalCommand(std::span<const std::string> args) {
  util::Flags flags;
  flags.Add("preset", "NAME", "learner preset: default or paper", "default")
      .Add("budget", "STEPS", "environment steps (all envs together)", "200000")
      .Add("envs", "N", "environments stepped together", "preset")
      .Add("seed", "N", "seed of every random stream", "1")
      .Add("eval-every", "STEPS", "evaluate every this many env steps", "20000")
      .Add("samples-per-insert", "R", "replay ratio of the rate limiter", "preset")
      .Add("min-replay", "N", "transitions before the first update", "preset")
      .Add("her", "K", "hindsight relabels per step (0: off)", "preset")
      .Add("noise-std", "S", "OU exploration standard deviation", "preset")
      .Add("noise-decay", "R", "OU standard deviation decay rate per sample", "preset")
      .Add("noise-min", "S", "OU standard deviation floor", "preset")
      .Add("random-steps", "N", "uniform random steps per env before the actor acts", "preset")
      .Add("actor", "W,W,..", "actor hidden widths (overrides the preset)")
      .Add("critic", "W,W,..", "critic hidden widths (overrides the preset)")
      .Add("n-step", "N", "n-step return horizon (overrides the preset)")
      .Add("tau", "T", "target update rate (overrides the preset)")
      .Add("lr-actor", "LR", "actor learning rate (overrides the preset)")
      .Add("lr-critic", "LR", "critic learning rate (overrides the preset)")
      .Add("reward-success", "R", "reward inside the threshold (paper 500)")
      .Add("reward-distance", "C", "distance weight outside (paper 0.001)")
      .Add("reward-inside", "C", "distance weight inside (paper 0)")
      .Add("reward-action", "C", "action L1 weight (paper 0.05)")
      .Add("reward-axis", "C", "per-axis error weight (paper 0.0003)")
      .Add("obs-scale", "S", "observation error scale, 1/mm (env default 0.01)")
      .Add("noise-theta", "T", "OU mean attraction constant", "preset")
      .Add("out", "FILE", "write the best actor as a policy file (softarm.proto.PolicyFile)")
      .AddBool("hold", "episodes go on after reaching (the hold variant; default preset)")
      .AddBool("paper-episodes", "episodes end on reaching (the paper; paper preset)")
      .AddBool("stop-at-bars", "stop once an evaluation meets the paper's bars")
      .AddBool("help", "show this help");
  agent::TrainerSettings s;
  try {
    flags.Parse(args);
    if (flags.GetBool("help")) {
      std::cout << "usage: softarm train-local [flags]\n\nTrains in one process without DDS and "
                   "prints one line per evaluation.\n\nflags:\n"
                << flags.Help();
      return kExitOk;
    }
    const std::string preset = flags.GetOr("preset", "default");
    auto p = agent::TrainerPreset(preset);
    if (!p) {
      std::cerr << "softarm train-local: unknown --preset '" << preset << "'\n";
      return kExitUsage;
    }
    s = *p;
    // Every flag overrides the preset only when given.
    s.env_step_budget = flags.GetInt("budget", 200000);
    s.rollout.num_envs = static_cast<int>(flags.GetInt("envs", s.rollout.num_envs));
    s.learner.seed = static_cast<std::uint64_t>(flags.GetInt("seed", 1));
    s.rollout.seed = s.learner.seed + 1000;
    s.eval_every_env_steps = flags.GetInt("eval-every", 20000);
    s.rate_limiter.samples_per_insert =
        flags.GetDouble("samples-per-insert", s.rate_limiter.samples_per_insert);
    s.rate_limiter.min_size_to_sample =
        flags.GetInt("min-replay", s.rate_limiter.min_size_to_sample);
    s.rollout.hindsight.relabels_per_step =
        static_cast<int>(flags.GetInt("her", s.rollout.hindsight.relabels_per_step));
    OuNoiseFlags(flags, &s.rollout.noise);
    s.rollout.random_steps = static_cast<int>(flags.GetInt("random-steps", s.rollout.random_steps));
    if (flags.GetBool("hold")) s.env.terminate_on_success = false;
    if (flags.GetBool("paper-episodes")) s.env.terminate_on_success = true;
    s.stop_at_paper_bars = flags.GetBool("stop-at-bars");
    s.eval.keep_traces = false;
    auto widths = [&](const char* name, std::vector<int>* out) {
      auto v = flags.Get(name);
      if (!v) return;
      out->clear();
      size_t pos = 0;
      while (pos <= v->size()) {
        const size_t comma = std::min(v->find(',', pos), v->size());
        auto w = util::ParseInt(std::string_view(*v).substr(pos, comma - pos));
        if (!w || *w < 1) throw util::FlagError(std::string("flag --") + name + ": bad widths");
        out->push_back(static_cast<int>(*w));
        pos = comma + 1;
      }
    };
    widths("actor", &s.learner.actor_hidden);
    widths("critic", &s.learner.critic_hidden);
    s.learner.n_step = static_cast<int>(flags.GetInt("n-step", s.learner.n_step));
    s.rollout.n_step = s.learner.n_step;
    s.learner.tau = static_cast<float>(flags.GetDouble("tau", s.learner.tau));
    s.learner.actor_optimizer.learning_rate =
        static_cast<float>(flags.GetDouble("lr-actor", s.learner.actor_optimizer.learning_rate));
    s.learner.critic_optimizer.learning_rate =
        static_cast<float>(flags.GetDouble("lr-critic", s.learner.critic_optimizer.learning_rate));
    env::RewardSettings& r = s.env.reward;
    r.success_reward = flags.GetDouble("reward-success", r.success_reward);
    r.distance_coeff = flags.GetDouble("reward-distance", r.distance_coeff);
    r.inside_distance_coeff = flags.GetDouble("reward-inside", r.inside_distance_coeff);
    r.action_coeff = flags.GetDouble("reward-action", r.action_coeff);
    r.axis_coeff = flags.GetDouble("reward-axis", r.axis_coeff);
    s.env.observation.error_scale = flags.GetDouble("obs-scale", s.env.observation.error_scale);

  } catch (const util::FlagError& e) {
    std::cerr << "softarm train-local: " << e.what() << "\n";
    return kExitUsage;
  }
  if (auto e = s.Validate()) {
    std::cerr << "softarm train-local: " << *e << "\n";
    return kExitUsage;
  }
  nn::SetBlasThreads(1);
  agent::Trainer trainer(s);
  const auto start = std::chrono::steady_clock::now();
  trainer.Train([&](const agent::TrainerProgress& p) {
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << std::fixed << std::setprecision(2) << "t=" << t << "s env_steps=" << p.env_steps
              << " updates=" << p.updates << " train_success=" << p.episodes.success_rate()
              << " train_final_dist=" << p.episodes.mean_final_distance()
              << " eval_success=" << p.eval->position_success_rate
              << " ss_mean=" << p.eval->steady_state_mean_mm
              << " ss_max=" << p.eval->steady_state_max_mm
              << " track_mean=" << p.eval->tracking_mean_mm
              << " track_max=" << p.eval->tracking_max_mm
              << " reach_steps=" << p.eval->mean_steps_to_reach << " score=" << p.eval->score
              << " bars=" << p.eval->meets_paper_bars << " critic_loss=" << p.update->critic_loss
              << " q=" << p.update->mean_q << std::endl;
  });
  if (auto out = flags.Get("out")) {
    proto::PolicyFile file;
    file.set_format_version(wire::kPolicyFileFormatVersion);
    *file.mutable_actor() = wire::MlpToProto(trainer.best_actor());
    *file.mutable_environment() = wire::ToProto(s.env);
    file.set_run_id("train-local");
    std::string error;
    if (!wire::SavePolicyFile(*out, file, &error)) {
      std::cerr << "softarm train-local: " << error << "\n";
      return kExitFailure;
    }
    std::cout << "best_actor=" << *out << " best_score=" << trainer.best_report().score << "\n";
  }
  return kExitOk;
}

}  // namespace softarm::cli
