#include "libs/eval/evaluation.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace softarm::eval {
namespace {

TEST(EvaluationTest, IkBaselineMeetsThePapersBars) {
  const env::EnvSettings env_settings;
  EvalSettings settings;
  settings.heldout_count = 10;
  const EvalReport report =
      Evaluate(env_settings, settings, IkBaselineController(arm::PccModel(), 1.0));
  ASSERT_EQ(report.tasks.size(), 2u + 10u + 4u);
  EXPECT_EQ(report.position_success_rate, 1.0);
  EXPECT_LT(report.steady_state_max_mm, 0.01);
  EXPECT_LT(report.tracking_max_mm, 1.0);
  EXPECT_TRUE(report.meets_paper_bars);
  EXPECT_GT(report.score, 99.0);
  // The paper's target (162, 72, 307) needs 26 one-millimetre steps at most.
  EXPECT_EQ(report.tasks[0].name, "paper_a");
  EXPECT_LE(report.tasks[0].steps_to_reach, 26);
  EXPECT_EQ(report.tasks[0].trace.size(), 200u);
}

TEST(EvaluationTest, IdleControllerFailsEveryPositionTask) {
  EvalSettings settings;
  settings.heldout_count = 4;
  settings.include_curves = false;
  const EvalReport report = Evaluate(
      env::EnvSettings(), settings,
      [](const env::BatchedReachEnv&, std::span<float> a) { std::fill(a.begin(), a.end(), 0.0f); });
  EXPECT_EQ(report.position_success_rate, 0.0);
  EXPECT_FALSE(report.meets_paper_bars);
  EXPECT_GT(report.steady_state_mean_mm, 10.0);
  EXPECT_LT(report.score, 0.0);
  for (const TaskResult& r : report.tasks) {
    if (!r.tracking) {
      EXPECT_EQ(r.steps_to_reach, -1);
    }
  }
}

TEST(EvaluationTest, PassingThroughTheTargetIsNotSuccess) {
  // Drives straight up forever: passes (0, 0, 360) on the way, never holds it.
  const env::PositionTask task{"up", {0, 0, 360}};
  const TaskResult r = RunPosition(
      env::EnvSettings(), task, 100, 20,
      [](const env::BatchedReachEnv&, std::span<float> a) { std::fill(a.begin(), a.end(), 1.0f); });
  EXPECT_GT(r.steps_to_reach, 0);
  EXPECT_FALSE(r.success);
}

TEST(EvaluationTest, TrackingErrorIsMeasuredAfterTheSettlePeriod) {
  const env::Trajectory line = env::Trajectory::Line("l", {30, 80, 339}, {100, 170, 310}, 0.5, 40);
  const TaskResult r =
      RunTrajectory(env::EnvSettings(), line, IkBaselineController(arm::PccModel(), 1.0));
  EXPECT_TRUE(r.tracking);
  EXPECT_EQ(static_cast<int>(r.trace.size()), line.num_steps());
  EXPECT_LT(r.max_error_mm, 1.0);
  EXPECT_LE(r.mean_error_mm, r.max_error_mm);
  // During the settle period the arm is still travelling from the straight start.
  EXPECT_GT(r.trace[0].error_mm, 5.0);
}

}  // namespace
}  // namespace softarm::eval
