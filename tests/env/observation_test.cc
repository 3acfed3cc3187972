// The observation layout: one builder, the paper's layout as the default, the env and
// hindsight-free paths agreeing with it, start modes and moving targets.
#include "libs/env/observation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "libs/env/reach_env.h"

namespace softarm::env {
namespace {

const ObservationLayout kFull{
    {ObsBlock::kError, ObsBlock::kPreviousAction, ObsBlock::kLengths, ObsBlock::kTargetVelocity},
    0.05,
    0.5};

TEST(ObservationTest, PaperLayoutIsTheDefaultAndHasNineFloats) {
  const ObservationLayout paper;
  EXPECT_TRUE(IsPaperLayout(paper));
  EXPECT_EQ(ObservationSize(paper), kObsDim);
  EXPECT_EQ(ObservationSize(kFull), 18);
  EXPECT_EQ(BlockOffset(kFull, ObsBlock::kLengths), 9);
  EXPECT_EQ(BlockOffset(kFull, ObsBlock::kTargetVelocity), 15);
  EXPECT_EQ(BlockOffset(paper, ObsBlock::kLengths), -1);
}

TEST(ObservationTest, BuildsEachBlockInLayoutOrder) {
  const double error[3] = {10, -20, 40};
  const float action[6] = {0.1f, -0.2f, 0.3f, -0.4f, 0.5f, -0.6f};
  const double lengths[6] = {120, 200, 160, 140, 180, 160};
  const double velocity[3] = {1, -2, 3};
  ObservationLayout layout = kFull;
  layout.blocks = {ObsBlock::kTargetVelocity, ObsBlock::kLengths, ObsBlock::kError};
  float out[kMaxObsDim];
  BuildObservation(layout, {error, action, lengths, velocity, 120, 200}, out);
  EXPECT_FLOAT_EQ(out[0], 0.5f);
  EXPECT_FLOAT_EQ(out[2], 1.5f);
  EXPECT_FLOAT_EQ(out[3], -1.0f);  // 120 -> -1
  EXPECT_FLOAT_EQ(out[4], 1.0f);   // 200 -> +1
  EXPECT_FLOAT_EQ(out[5], 0.0f);   // 160 -> 0
  EXPECT_FLOAT_EQ(out[9], 0.5f);   // 10 mm * 0.05
  EXPECT_FLOAT_EQ(out[11], 2.0f);
}

TEST(ObservationTest, ErrorFineIsTheErrorAtMillimetreResolutionAndBounded) {
  const double error[3] = {1, -0.5, 400};
  const float action[6] = {};
  const double lengths[6] = {160, 160, 160, 160, 160, 160};
  const double velocity[3] = {};
  ObservationLayout layout;
  layout.blocks = ParseObservationBlocks("error,error_fine");
  layout.error_fine_mm = 2.0;
  ASSERT_EQ(ObservationSize(layout), 6);
  EXPECT_EQ(BlockOffset(layout, ObsBlock::kErrorFine), 3);
  float out[kMaxObsDim];
  BuildObservation(layout, {error, action, lengths, velocity, 120, 200}, out);
  EXPECT_FLOAT_EQ(out[0], 0.05f);            // 1 mm in the coarse block
  EXPECT_FLOAT_EQ(out[3], std::tanh(0.5f));  // and 0.46 in the fine one
  EXPECT_FLOAT_EQ(out[4], std::tanh(-0.25f));
  EXPECT_FLOAT_EQ(out[5], 1.0f);  // far away it saturates, never grows
  // An error block: the zero-anchored actor's anchor zeroes it.
  EXPECT_EQ(AnchorKeep(layout), std::vector<float>(6, 0.0f));
  EXPECT_FALSE(ValidateLayout(layout).has_value());
  for (double bad : {0.0, -1.0, std::nan("")}) {
    layout.error_fine_mm = bad;
    ASSERT_TRUE(ValidateLayout(layout).has_value());
    EXPECT_NE(ValidateLayout(layout)->find("error_fine_mm"), std::string::npos);
  }
}

TEST(ObservationTest, ParsesFormatsAndRejectsBadLayouts) {
  const auto blocks = ParseObservationBlocks("error,lengths");
  EXPECT_EQ(FormatObservationBlocks(blocks), "error,lengths");
  EXPECT_THROW(ParseObservationBlocks("error,speed"), std::invalid_argument);
  EXPECT_THROW(ParseObservationBlocks("error,error"), std::invalid_argument);
  ObservationLayout no_error;
  no_error.blocks = {ObsBlock::kLengths};
  EXPECT_TRUE(ValidateLayout(no_error).has_value());
  ObservationLayout unknown;
  unknown.blocks = {ObsBlock::kError, static_cast<ObsBlock>(99)};
  EXPECT_TRUE(ValidateLayout(unknown).has_value());
  EXPECT_FALSE(ValidateLayout(kFull).has_value());
}

TEST(ObservationTest, EnvObservationMatchesTheBuilder) {
  EnvSettings s;
  s.observation = kFull;
  BatchedReachEnv env(s, 3, 7);
  ASSERT_EQ(env.obs_dim(), 18);
  std::vector<float> actions(3 * kActionDim, 0.5f);
  env.Step(actions);
  env.SetTarget(1, env.target(1) + Eigen::Vector3d(1, 2, 3));
  for (int e = 0; e < 3; ++e) {
    const Eigen::Vector3d err = env.target(e) - env.tip(e);
    const arm::Lengths l = env.lengths(e);
    const double v[3] = {e == 1 ? 1.0 : 0.0, e == 1 ? 2.0 : 0.0, e == 1 ? 3.0 : 0.0};
    const float a[6] = {0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f};
    float want[kMaxObsDim];
    BuildObservation(kFull, {err.data(), a, l.data(), v, s.arm.min_length_mm, s.arm.max_length_mm},
                     want);
    for (int k = 0; k < 18; ++k) {
      EXPECT_FLOAT_EQ(env.observations()[e * 18 + k], want[k]) << e << " " << k;
    }
  }
}

TEST(StartModeTest, PreviousStartsWhereTheLastEpisodeEnded) {
  EnvSettings s;
  s.start = StartMode::kPrevious;
  s.max_steps = 5;
  BatchedReachEnv env(s, 1, 3);
  std::vector<float> actions(kActionDim, 1.0f);
  for (int i = 0; i < 5; ++i) env.Step(actions);
  const arm::Lengths before = env.lengths(0);
  EXPECT_NE(before, arm::PccModel(s.arm).InitialLengths());
  ASSERT_EQ(env.ResetFinished(), 1);
  EXPECT_EQ(env.lengths(0), before);
}

TEST(StartModeTest, RandomStartsSpreadOverTheBounds) {
  EnvSettings s;
  s.start = StartMode::kRandom;
  BatchedReachEnv env(s, 64, 5);
  double lo = 1e9, hi = -1e9;
  for (int e = 0; e < 64; ++e) {
    for (int k = 0; k < 6; ++k) {
      const double l = env.lengths(e)[k];
      EXPECT_GE(l, s.arm.min_length_mm);
      EXPECT_LE(l, s.arm.max_length_mm);
      lo = std::min(lo, l);
      hi = std::max(hi, l);
    }
  }
  EXPECT_LT(lo, 130);
  EXPECT_GT(hi, 190);
}

TEST(MotionTest, MovingTargetsMoveAtMostTheirSpeedAndShowTheirVelocity) {
  EnvSettings s;
  s.observation = kFull;
  s.terminate_on_success = false;
  s.motion.moving_fraction = 1.0;
  s.motion.max_speed_mm_per_step = 3.0;
  s.task_region.whole_arm = true;
  BatchedReachEnv env(s, 32, 11);
  std::vector<float> actions(32 * kActionDim, 0.0f);
  int moved = 0;
  for (int step = 0; step < 50; ++step) {
    std::vector<Eigen::Vector3d> before(32);
    for (int e = 0; e < 32; ++e) before[e] = env.target(e);
    env.Step(actions);
    for (int e = 0; e < 32; ++e) {
      ASSERT_TRUE(env.target_moving(e));
      const Eigen::Vector3d d = env.target(e) - before[e];
      // Curves step by a local linearisation; allow its error.
      EXPECT_LE(d.norm(), 3.0 * 1.5 + 1e-9) << e;
      moved += d.norm() > 1e-3;
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(env.observations()[e * 18 + 15 + k], d[k] * 0.5, 1e-4);
      }
    }
  }
  EXPECT_GT(moved, 32 * 50 / 2);
}

TEST(MotionTest, NoMotionByDefault) {
  EnvSettings s;
  BatchedReachEnv env(s, 8, 1);
  std::vector<float> actions(8 * kActionDim, 0.0f);
  const Eigen::Vector3d t0 = env.target(3);
  env.Step(actions);
  EXPECT_EQ(env.target(3), t0);
  EXPECT_FALSE(env.target_moving(3));
}

}  // namespace
}  // namespace softarm::env
