#include "libs/eval/evaluation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "libs/eval/ranking.h"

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

TEST(EvaluationTest, TrackingNamesTheStepOfItsLargestErrorAfterTheSettlePeriod) {
  // A still arm: the error is largest in the settle period (the arm never leaves the
  // straight pose), which does not count, and after it grows as the target moves away.
  const env::Trajectory line = env::Trajectory::Line("l", {0, 0, 300}, {40, 0, 300}, 1.0, 30);
  const TaskResult r = RunTrajectory(
      env::EnvSettings(), line,
      [](const env::BatchedReachEnv&, std::span<float> a) { std::fill(a.begin(), a.end(), 0.0f); });
  ASSERT_EQ(static_cast<int>(r.trace.size()), line.num_steps());
  EXPECT_EQ(r.max_error_step, line.num_steps() - 1);
  EXPECT_DOUBLE_EQ(r.max_error_mm, r.trace.back().error_mm);
  // The way back: the largest error of the tracked part is at its first step.
  const env::Trajectory back = env::Trajectory::Line("b", {40, 0, 330}, {0, 0, 330}, 1.0, 30);
  const TaskResult b = RunTrajectory(
      env::EnvSettings(), back,
      [](const env::BatchedReachEnv&, std::span<float> a) { std::fill(a.begin(), a.end(), 0.0f); });
  EXPECT_EQ(b.max_error_step, back.settle_steps());
}

TEST(EvaluationTest, PlantEqualToTheTrainingArmChangesNothing) {
  EvalSettings settings;
  settings.heldout_count = 4;
  settings.include_curves = false;
  const Controller ik = IkBaselineController(arm::PccModel(), 1.0);
  const EvalReport nominal = Evaluate(env::EnvSettings(), settings, ik);
  settings.plant_arm = arm::ArmParams();
  for (bool feedback : {false, true}) {
    settings.plant_feedback = feedback;
    const EvalReport same = Evaluate(env::EnvSettings(), settings, ik);
    ASSERT_EQ(same.tasks.size(), nominal.tasks.size());
    for (size_t t = 0; t < same.tasks.size(); ++t) {
      // Open loop the plant is commanded lengths through float increments: equal to
      // rounding.
      EXPECT_NEAR(same.tasks[t].steady_state_error_mm, nominal.tasks[t].steady_state_error_mm,
                  1e-5);
      EXPECT_NEAR(same.tasks[t].mean_error_mm, nominal.tasks[t].mean_error_mm, 1e-5);
    }
  }
}

TEST(EvaluationTest, OpenLoopErrorIsMeasuredOnThePlant) {
  // A schedule computed on the training model and replayed on a longer connector: the
  // model's tip sits on the target, the plant's tip does not.
  EvalSettings settings;
  settings.heldout_count = 4;
  settings.include_curves = false;
  arm::ArmParams plant;
  plant.connector_mm *= 1.10;
  settings.plant_arm = plant;
  const EvalReport open_loop =
      Evaluate(env::EnvSettings(), settings, IkBaselineController(arm::PccModel(), 1.0));
  EXPECT_GT(open_loop.steady_state_mean_mm, 0.5);
  // Open loop the plant's lengths equal the model's, so the tip error is the model error
  // at those lengths: the controller never corrects it.
  const arm::PccModel plant_model(plant);
  const StepTrace& last = open_loop.tasks[0].trace.back();
  EXPECT_NEAR((plant_model.Tip(last.lengths) - last.target).norm(), last.error_mm, 1e-6);

  // Told the plant (and observing it), the same controller holds the targets again.
  settings.plant_feedback = true;
  const EvalReport closed =
      Evaluate(env::EnvSettings(), settings, IkBaselineController(arm::PccModel(plant), 1.0));
  EXPECT_LT(closed.steady_state_mean_mm, 0.01);
}

TEST(EvaluationTest, OpenLoopCommandsLengthsSoWiderBoundsChangeNothing) {
  // The model stops a chamber at 200 mm; a plant allowed 220 mm is commanded the same
  // lengths, not the increments the policy kept pushing against the model's bound.
  EvalSettings settings;
  settings.heldout_count = 2;
  settings.include_curves = false;
  const Controller push = [](const env::BatchedReachEnv&, std::span<float> a) {
    for (size_t i = 0; i < a.size(); ++i) a[i] = i % 6 == 1 ? 1.0f : 0.0f;
  };
  const EvalReport nominal = Evaluate(env::EnvSettings(), settings, push);
  arm::ArmParams plant;
  plant.max_length_mm = 220;
  settings.plant_arm = plant;
  const EvalReport open_loop = Evaluate(env::EnvSettings(), settings, push);
  EXPECT_NEAR(open_loop.tasks[0].trace.back().lengths[1], 200.0, 1e-4);
  EXPECT_NEAR(open_loop.tasks[0].final_error_mm, nominal.tasks[0].final_error_mm, 1e-4);
  settings.plant_feedback = true;
  const EvalReport closed = Evaluate(env::EnvSettings(), settings, push);
  EXPECT_NEAR(closed.tasks[0].trace.back().lengths[1], 220.0, 1e-4);
}

TEST(EvaluationTest, GoalTiersOutrankTheScore) {
  proto::EvaluationReport spiky, steady;
  spiky.set_score(99.5);  // better mean errors, a 6 mm tracking spike
  spiky.set_position_success_rate(1.0);
  spiky.set_tracking_max_mm(6.0);
  steady.set_score(99.0);
  steady.set_position_success_rate(1.0);
  steady.set_meets_paper_bars(true);
  steady.set_steady_state_max_mm(2.0);
  steady.set_tracking_max_mm(3.0);
  EXPECT_EQ(GoalTier(spiky), 0);
  EXPECT_EQ(GoalTier(steady), 1);
  EXPECT_TRUE(Outranks(steady, spiky));
  EXPECT_FALSE(Outranks(spiky, steady));
  proto::EvaluationReport precise = steady;
  precise.set_score(98.0);
  precise.set_steady_state_max_mm(0.9);
  precise.set_tracking_max_mm(1.9);
  EXPECT_EQ(GoalTier(precise), 2);
  EXPECT_TRUE(Outranks(precise, steady));
  proto::EvaluationReport better = steady;
  better.set_score(99.2);
  EXPECT_TRUE(Outranks(better, steady));
}

TEST(EvaluationTest, PeakChamberRateGrowsWithTheTrajectorySpeed) {
  const arm::PccModel model;
  const arm::Lengths start = arm::Lengths::Constant(160.0);
  const double slow = PeakChamberRate(
      model, env::Trajectory::Line("l", {30, 80, 339}, {100, 170, 310}, 0.5, 5), start);
  const double fast = PeakChamberRate(
      model, env::Trajectory::Line("l", {30, 80, 339}, {100, 170, 310}, 2.0, 5), start);
  EXPECT_GT(slow, 0.0);
  EXPECT_NEAR(fast / slow, 4.0, 0.6);
  const double unreachable = PeakChamberRate(
      model, env::Trajectory::Line("far", {30, 80, 339}, {900, 0, 0}, 1.0, 5), start);
  EXPECT_TRUE(std::isinf(unreachable));
}

}  // namespace
}  // namespace softarm::eval

namespace softarm::eval {
namespace {

EvalSettings WorkspaceSuite() {
  EvalSettings s;
  s.heldout_count = 6;
  s.sequence_count = 2;
  s.sequence_length = 3;
  s.sequence_hold_steps = 80;
  s.tracking_speeds = {0.5, 2.0, 3.0};
  s.workspace_curves = 2;
  s.curve_length_mm = 40;
  s.keep_traces = false;
  return s;
}

env::EnvSettings WholeArm() {
  env::EnvSettings e;
  e.task_region.whole_arm = true;
  return e;
}

TEST(WorkspaceSuiteTest, HasSequencesSpeedsAndCurves) {
  const EvalSuite suite = BuildSuite(WholeArm(), WorkspaceSuite());
  EXPECT_EQ(suite.positions.size(), 2u + 6u);
  ASSERT_EQ(suite.sequences.size(), 2u);
  EXPECT_EQ(suite.sequences[1][2].name, "sequence_1_2");
  // (4 standard + 2 curves) per speed.
  ASSERT_EQ(suite.trajectories.size(), 3u * 6u);
  EXPECT_EQ(suite.trajectories[0].name(), "paper_line_1");
  EXPECT_EQ(suite.trajectories[6].name(), "paper_line_1@2");
  EXPECT_EQ(suite.trajectories[5].name(), "curve_1");
  // The same 40 mm curve at 0.5 and 3 mm/step: 80 and 13 moving steps, plus its start.
  const env::Trajectory& slow = suite.trajectories[4];
  const env::Trajectory& fast = suite.trajectories[16];
  EXPECT_EQ(fast.name(), "curve_0@3");
  EXPECT_NEAR(slow.num_steps() - slow.settle_steps(), 81, 1);
  EXPECT_NEAR(fast.num_steps() - fast.settle_steps(), 14, 1);
  EXPECT_EQ(slow.points().front(), fast.points().front());
  // Deterministic.
  const EvalSuite again = BuildSuite(WholeArm(), WorkspaceSuite());
  EXPECT_EQ(again.positions.back().target, suite.positions.back().target);
  EXPECT_EQ(again.sequences[0][1].target, suite.sequences[0][1].target);
}

TEST(WorkspaceSuiteTest, CurvesMoveAtTheirSpeed) {
  const arm::PccModel model;
  const env::Trajectory c =
      WorkspaceCurve("c", model, env::ResolvedTaskRegion(WholeArm()), 60, 1.5, 10, 3);
  for (int i = c.settle_steps() + 1; i < c.num_steps(); ++i) {
    EXPECT_NEAR((c.TargetAt(i) - c.TargetAt(i - 1)).norm(), 1.5, 0.05) << i;
  }
}

// Reachability is the arm's geometry: with actuation dynamics the quasi-static baseline
// misses most tasks, and they must still count for the policy (a run on such an arm
// once met the precision goal on an empty suite).
TEST(WorkspaceSuiteTest, ActuationDoesNotMakeTasksUnreachable) {
  env::EnvSettings e = WholeArm();
  EvalSettings s = WorkspaceSuite();
  EvalSuite ideal_suite = BuildSuite(e, s);
  MarkUnreachable(e, s, &ideal_suite);
  e.actuation.dead_time_steps = actuation::Uniform(2.0);
  e.actuation.lag_steps = actuation::Uniform(5.5);
  e.actuation.hysteresis_mm = actuation::Uniform(1.2);
  e.actuation.max_command_step_mm = 4.0;
  EvalSuite actuated_suite = BuildSuite(e, s);
  const EvalReport quasi_static = MarkUnreachable(e, s, &actuated_suite);
  EXPECT_EQ(actuated_suite.unreachable, ideal_suite.unreachable);
  EXPECT_LT(quasi_static.position_success_rate, 1.0) << "the quasi-static baseline's own report";
}

TEST(WorkspaceSuiteTest, BaselineUnreachableTasksAreLeftOutOfTheAggregates) {
  const env::EnvSettings e = WholeArm();
  EvalSettings s = WorkspaceSuite();
  EvalSuite suite = BuildSuite(e, s);
  suite.positions.push_back({"far_away", {0, 0, 1000}});
  const EvalReport baseline = MarkUnreachable(e, s, &suite);
  ASSERT_FALSE(suite.unreachable.empty());
  EXPECT_NE(std::find(suite.unreachable.begin(), suite.unreachable.end(), "far_away"),
            suite.unreachable.end());
  EXPECT_EQ(baseline.unreachable_count, static_cast<int>(suite.unreachable.size()));
  // What is left, the baseline does: that is what "unreachable" means.
  EXPECT_EQ(baseline.position_success_rate, 1.0);
  EXPECT_LE(baseline.tracking_max_mm, 5.0);
  ASSERT_EQ(baseline.by_speed.size(), 3u);
  EXPECT_EQ(baseline.by_speed[2].speed_mm_per_step, 3.0);
  // An idle policy fails every reachable position task, the far one not counted.
  const EvalReport idle = Evaluate(
      e, s, suite,
      [](const env::BatchedReachEnv&, std::span<float> a) { std::fill(a.begin(), a.end(), 0.0f); });
  EXPECT_EQ(idle.position_success_rate, 0.0);
  for (const TaskResult& r : idle.tasks) {
    if (r.name == "far_away") {
      EXPECT_TRUE(r.unreachable);
    }
  }
  // Sequence tasks are scored as position tasks: 2 + 6 + 1 + 6 of them.
  int positions = 0;
  for (const TaskResult& r : idle.tasks) positions += !r.tracking;
  EXPECT_EQ(positions, 15);
}

TEST(WorkspaceSuiteTest, SequencesStartWhereTheLastTargetEnded) {
  // The baseline holds each target of a sequence, so its second target starts from the
  // first one's lengths, not from the straight arm: it reaches it in fewer steps than
  // the straight-start distance would need when the two targets are close.
  EvalSettings s = WorkspaceSuite();
  s.heldout_count = 0;
  s.tracking_speeds = {0.5};
  s.include_curves = false;
  s.workspace_curves = 0;
  s.keep_traces = true;
  EvalSuite suite = BuildSuite(WholeArm(), s);
  const arm::PccModel model;
  const EvalReport r = Evaluate(WholeArm(), s, suite, IkBaselineController(model, 1.0));
  const TaskResult* second = nullptr;
  for (const TaskResult& t : r.tasks) {
    if (t.name == "sequence_0_1") second = &t;
  }
  ASSERT_NE(second, nullptr);
  ASSERT_EQ(second->trace.size(), 80u);
  const TaskResult* first = nullptr;
  for (const TaskResult& t : r.tasks) {
    if (t.name == "sequence_0_0") first = &t;
  }
  ASSERT_NE(first, nullptr);
  // Continuity: one action (at most 1 mm per chamber) separates the two holds.
  EXPECT_LE((second->trace.front().lengths - first->trace.back().lengths).cwiseAbs().maxCoeff(),
            1.0 + 1e-9);
}

}  // namespace
}  // namespace softarm::eval
