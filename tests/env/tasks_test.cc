#include "libs/env/tasks.h"

#include <gtest/gtest.h>

#include "libs/arm/ik.h"
#include "libs/env/reach_env.h"

namespace softarm::env {
namespace {

bool Reachable(const arm::PccModel& model, const Eigen::Vector3d& p) {
  return arm::SolveIk(model, p, model.InitialLengths()).error_mm < 0.01;
}

TEST(TasksTest, PaperTargetsAreThePapers) {
  const auto tasks = PaperPositionTasks();
  ASSERT_EQ(tasks.size(), 2u);
  EXPECT_EQ(tasks[0].target, Eigen::Vector3d(162, 72, 307));
  EXPECT_EQ(tasks[1].target, Eigen::Vector3d(-91, 147, 311));
}

TEST(TasksTest, EveryGeneratedTrainingTargetIsReachable) {
  const EnvSettings settings;
  BatchedReachEnv env(settings, 64, 5);
  for (int round = 0; round < 4; ++round) {
    for (int e = 0; e < env.num_envs(); ++e) {
      EXPECT_TRUE(Reachable(env.model(), env.target(e))) << env.target(e).transpose();
      EXPECT_GE((env.target(e) - Eigen::Vector3d(0, 0, 340)).norm(),
                settings.task_region.min_start_distance_mm);
    }
    env.ResetAll();
  }
}

TEST(TasksTest, HeldOutSetIsSeededReachableAndDistinctFromTraining) {
  const arm::PccModel model;
  const TaskRegion region;
  const auto a = HeldOutPositionTasks(model, region, 20, 1);
  const auto b = HeldOutPositionTasks(model, region, 20, 1);
  const auto c = HeldOutPositionTasks(model, region, 20, 2);
  ASSERT_EQ(a.size(), 20u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].target, b[i].target);
    EXPECT_NE(a[i].target, c[i].target);
    EXPECT_TRUE(Reachable(model, a[i].target));
  }
  BatchedReachEnv train(EnvSettings(), 20, 1);
  for (int i = 0; i < 20; ++i) EXPECT_NE(train.target(i), a[i].target);
}

TEST(TasksTest, RegionCoversThePapersPoints) {
  // The notes' chamber lengths for every paper target and line end lie in the region's box.
  const double lengths[6][6] = {
      {165.0, 185.3, 162.3, 172.7, 168.8, 173.2}, {159.3, 170.9, 183.7, 174.3, 172.1, 169.6},
      {159.6, 170.7, 166.7, 165.9, 165.6, 165.7}, {164.1, 191.9, 177.8, 182.5, 175.6, 179.1},
      {165.2, 174.7, 162.7, 167.8, 167.1, 168.0}, {165.7, 190.2, 165.9, 176.8, 171.2, 176.8}};
  const TaskRegion region;
  for (const auto& row : lengths) {
    for (double l : row) {
      EXPECT_GE(l, region.min_length_mm);
      EXPECT_LE(l, region.max_length_mm);
    }
  }
}

TEST(TasksTest, EveryTrajectoryPointIsReachable) {
  const arm::PccModel model;
  for (const Trajectory& t : StandardTrajectories()) {
    // Follow the path with warm starts, as a controller would.
    arm::Lengths l = model.InitialLengths();
    for (int s = 0; s < t.num_steps(); s += 5) {
      const arm::IkResult r = arm::SolveIk(model, t.TargetAt(s), l);
      EXPECT_LT(r.error_mm, 0.01) << t.name() << " step " << s;
      l = r.lengths;
    }
  }
}

TEST(TasksTest, LineHasSettlePeriodAndConfiguredSpeed) {
  const Trajectory t = Trajectory::Line("l", {0, 0, 300}, {10, 0, 300}, 0.5, 7);
  EXPECT_EQ(t.settle_steps(), 7);
  EXPECT_EQ(t.num_steps(), 7 + 20);
  for (int s = 0; s < 7; ++s) EXPECT_EQ(t.TargetAt(s), Eigen::Vector3d(0, 0, 300));
  EXPECT_NEAR((t.TargetAt(8) - t.TargetAt(7)).norm(), 0.5, 1e-12);
  EXPECT_EQ(t.TargetAt(26), Eigen::Vector3d(10, 0, 300));
  EXPECT_EQ(t.TargetAt(1000), Eigen::Vector3d(10, 0, 300));
}

TEST(TasksTest, PaperLinesStartAndEndAtThePapersPoints) {
  const auto lines = PaperTrajectories(1.0, 10);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].TargetAt(0), Eigen::Vector3d(30, 80, 339));
  EXPECT_NEAR((lines[0].points().back() - Eigen::Vector3d(100, 170, 310)).norm(), 0, 1e-9);
  EXPECT_EQ(lines[1].TargetAt(0), Eigen::Vector3d(90, 30, 340));
  EXPECT_NEAR((lines[1].points().back() - Eigen::Vector3d(170, 100, 300)).norm(), 0, 1e-9);
}

TEST(TasksTest, TimedPointsInterpolateAndRejectBadInput) {
  const Trajectory t = Trajectory::FromTimedPoints(
      "user", {{0, {0, 0, 300}}, {4, {4, 0, 300}}, {6, {4, 2, 300}}}, 2);
  EXPECT_EQ(t.num_steps(), 2 + 7);
  EXPECT_EQ(t.TargetAt(2 + 2), Eigen::Vector3d(2, 0, 300));
  EXPECT_EQ(t.TargetAt(2 + 5), Eigen::Vector3d(4, 1, 300));
  EXPECT_THROW(Trajectory::FromTimedPoints("bad", {{0, {0, 0, 0}}, {0, {1, 0, 0}}}, 0),
               std::invalid_argument);
  EXPECT_THROW(Trajectory::FromTimedPoints("bad", {{1, {0, 0, 0}}}, 0), std::invalid_argument);
  EXPECT_THROW(TrajectoryByName("nope"), std::invalid_argument);
  EXPECT_EQ(TrajectoryByName("helix").name(), "helix");
}

}  // namespace
}  // namespace softarm::env
