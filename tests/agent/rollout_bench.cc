// Google Benchmark of the acting side (not a ctest test): one RolloutActor::Step of the
// default preset's 64 envs with hindsight, with and without the IK teacher's labels.
//   build/tests/agent/agent_rollout_bench --benchmark_min_time=2
// env_steps_per_s is per second of this thread's CPU time.
#include <benchmark/benchmark.h>

#include <random>

#include "libs/agent/rollout.h"
#include "libs/agent/trainer_settings.h"

namespace softarm::agent {
namespace {

class NullSink : public rl::TransitionSink {
 public:
  void Add(const rl::TransitionView& t) override { teacher += !t.teacher_action.empty(); }
  long teacher = 0;
};

void BM_RolloutStep(benchmark::State& state, bool teacher) {
  TrainerSettings s = *TrainerPreset("default");
  s.rollout.teacher_actions = teacher;
  nn::Mlp actor = MakeActor(s.learner.obs_dim, s.learner.action_dim, s.learner.actor_hidden,
                            s.learner.actor_anchor_keep);
  std::mt19937_64 rng(1);
  actor.Initialize(rng, 3e-3f);
  RolloutActor rollout(s.env, actor, s.rollout);
  NullSink sink;
  long steps = 0;
  for (auto _ : state) {
    rollout.Step(&sink);
    steps += s.rollout.num_envs;
  }
  state.counters["env_steps_per_s"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["labelled"] = static_cast<double>(sink.teacher);
}
BENCHMARK_CAPTURE(BM_RolloutStep, plain, false);
BENCHMARK_CAPTURE(BM_RolloutStep, teacher, true);

}  // namespace
}  // namespace softarm::agent

BENCHMARK_MAIN();
