// The learning test of the single-process reference trainer: bounded by environment
// steps, deterministic for its seed, asserting the success rate on the paper's fixed
// position targets (reach within 5 mm and hold: steady-state over the final 50 of 200
// steps within 5 mm).
#include <gtest/gtest.h>

#include "libs/agent/trainer.h"
#include "libs/nn/gemm.h"

namespace softarm::agent {
namespace {

// The default preset's learner, observation layout, starts and moving targets, on the
// paper's task box and suite (the whole workspace takes longer; docs/tuning.md).
TEST(LearningTest, DefaultPresetLearnsThePapersPositionTargets) {
  nn::SetBlasThreads(1);
  TrainerSettings s = *TrainerPreset("default");
  s.env.task_region.whole_arm = false;
  s.eval = eval::EvalSettings();
  s.stop_at_precision_goal = false;
  s.learner.seed = 1;
  s.rollout.seed = 1001;
  s.env_step_budget = 240'000;
  s.eval_every_env_steps = 40'000;
  s.eval.keep_traces = false;
  Trainer trainer(s);
  trainer.Train();
  // The trainer keeps the best policy by the suite's score, as the evaluator does.
  const eval::EvalReport& best = trainer.best_report();
  int paper_successes = 0;
  for (const eval::TaskResult& r : best.tasks) {
    if (r.name == "paper_a" || r.name == "paper_b") {
      paper_successes += r.success;
      EXPECT_LT(r.steady_state_error_mm, 5.0) << r.name;
    }
  }
  EXPECT_EQ(paper_successes, 2);
  EXPECT_GE(best.position_success_rate, 0.9);
  std::printf("best: score %.2f success %.2f steady-state mean %.2f mm tracking mean %.2f mm\n",
              best.score, best.position_success_rate, best.steady_state_mean_mm,
              best.tracking_mean_mm);
}

}  // namespace
}  // namespace softarm::agent
