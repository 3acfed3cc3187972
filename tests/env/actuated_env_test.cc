// The environment with actuation dynamics: the chambers follow the actuation model, the
// actions move the commands, the observation carries the model's state, and the
// model-based controllers behave as their contracts say.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "libs/actuation/actuator.h"
#include "libs/env/actuated_ik.h"
#include "libs/env/reach_env.h"

namespace softarm::env {
namespace {

// The actuation issue's arm: 2-step dead time, a 4.5-6.5-step lag, 0.8-1.5 mm of
// hysteresis and a few per cent of gain error.
actuation::ActuationParams HydraulicArm() {
  actuation::ActuationParams p;
  p.dead_time_steps = actuation::Uniform(2.0);
  p.lag_steps = {4.5, 5.0, 5.5, 6.0, 6.5, 5.2};
  p.hysteresis_mm = {0.8, 1.0, 1.2, 1.5, 0.9, 1.3};
  p.map_gain = {1.03, 0.97, 1.05, 0.96, 1.02, 1.04};
  p.max_command_step_mm = 4.0;
  return p;
}

EnvSettings Settings(bool actuated) {
  EnvSettings s;
  s.terminate_on_success = false;
  if (actuated) s.actuation = HydraulicArm();
  return s;
}

TEST(ActuatedEnvTest, IdealActuationCommandsAreTheLengths) {
  BatchedReachEnv env(Settings(false), 2, 7);
  EXPECT_TRUE(env.ideal_actuation());
  const std::vector<float> a = {0.5f, -1.0f, 0.25f, 0.0f, 1.0f, -0.5f,
                                1.0f, 1.0f,  1.0f,  1.0f, 1.0f, 1.0f};
  const arm::Lengths before = env.lengths(0);
  env.Step(a);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(env.lengths(0)[k], before[k] + a[k] * 1.0);
    EXPECT_EQ(env.commands(0)[k], env.lengths(0)[k]);
  }
}

TEST(ActuatedEnvTest, ChambersFollowTheActuationModelOfTheCommands) {
  const EnvSettings s = Settings(true);
  BatchedReachEnv env(s, 1, 7);
  ASSERT_FALSE(env.ideal_actuation());
  actuation::ArmActuator reference(s.actuation, s.arm.initial_length_mm, s.arm.min_length_mm,
                                   s.arm.max_length_mm);
  actuation::ArmActuator::Chambers c;
  for (int k = 0; k < 6; ++k) c[k] = env.commands(0)[k];
  reference.Rest(c);
  for (int t = 0; t < 40; ++t) {
    std::vector<float> a(6);
    for (int k = 0; k < 6; ++k) a[k] = static_cast<float>(std::sin(0.3 * t + k));
    env.Step(a);
    for (int k = 0; k < 6; ++k) c[k] = std::clamp(c[k] + a[k] * 4.0, 120.0, 200.0);
    reference.Step(c);
    for (int k = 0; k < 6; ++k) {
      EXPECT_DOUBLE_EQ(env.commands(0)[k], c[k]) << "step " << t;
      EXPECT_DOUBLE_EQ(env.lengths(0)[k], reference.lengths()[k]) << "step " << t;
    }
    EXPECT_NEAR((env.tip(0) - env.model().Tip(env.lengths(0))).norm(), 0.0, 1e-9);
  }
}

TEST(ActuatedEnvTest, ADeadTimeHoldsTheChambersForTwoSteps) {
  EnvSettings s = Settings(false);
  s.actuation.dead_time_steps = actuation::Uniform(2.0);
  BatchedReachEnv env(s, 1, 3);
  const arm::Lengths start = env.lengths(0);
  const std::vector<float> up(6, 1.0f);
  env.Step(up);
  EXPECT_EQ(env.lengths(0), start);
  EXPECT_EQ(env.commands(0)[0], start[0] + 1.0);
  env.Step(up);
  EXPECT_EQ(env.lengths(0), start);
  env.Step(up);
  EXPECT_EQ(env.lengths(0)[0], start[0] + 1.0);
}

TEST(ActuatedEnvTest, ObservationCarriesTheActuationState) {
  EnvSettings s = Settings(true);
  s.observation.blocks = {ObsBlock::kError,           ObsBlock::kLengths,
                          ObsBlock::kChamberEstimate, ObsBlock::kCommandPending,
                          ObsBlock::kHysteresisState, ObsBlock::kCommandDirection};
  BatchedReachEnv env(s, 1, 3);
  ASSERT_EQ(env.obs_dim(), 3 + 5 * 6);
  const std::vector<float> a = {1, -1, 0, 0, 0, 0};
  env.Step(a);
  const std::span<const float> o = env.observations();
  // Commands moved at once; the chambers not yet (dead time): pending = +-4 mm.
  EXPECT_NEAR(o[3 + 0], 2.0 * (env.commands(0)[0] - 120.0) / 80.0 - 1.0, 1e-6);
  EXPECT_NEAR(o[9 + 0], 2.0 * (env.lengths(0)[0] - 120.0) / 80.0 - 1.0, 1e-6);
  EXPECT_NEAR(o[15 + 0], std::tanh(4.0 / kPendingScaleMm), 1e-6);
  EXPECT_NEAR(o[15 + 1], -std::tanh(4.0 / kPendingScaleMm), 1e-6);
  EXPECT_EQ(o[15 + 2], 0.0f);
  EXPECT_EQ(o[27 + 0], 1.0f);
  EXPECT_EQ(o[27 + 1], -1.0f);
  EXPECT_EQ(o[27 + 2], 0.0f);
  // After a long rise the plays trail at the bottom of their band.
  for (int t = 0; t < 30; ++t) env.Step(std::vector<float>{0.25f, 0, 0, 0, 0, 0});
  EXPECT_NEAR(env.observations()[21 + 0], -1.0f, 1e-6);
}

TEST(ActuatedEnvTest, ResetRestsTheActuationAtTheStartLengths) {
  const EnvSettings s = Settings(true);
  BatchedReachEnv env(s, 1, 3);
  arm::Lengths l;
  l << 150, 170, 160, 180, 140, 165;
  env.ResetTo(0, l, Eigen::Vector3d(0, 0, 300));
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(env.lengths(0)[k], l[k], 1e-9);
    // The gain error: the command for 150 mm is not 150.
    if (s.actuation.map_gain[k] != 1.0 && l[k] != s.arm.initial_length_mm) {
      EXPECT_GT(std::abs(env.commands(0)[k] - l[k]), 0.1);
    }
  }
}

// Holding a target on the hydraulic arm: the compensator reaches it to a fraction of a
// millimetre; the quasi-static baseline is off by millimetres (hysteresis and gain).
TEST(ActuatedEnvTest, TheCompensatorHoldsATargetTheQuasiStaticBaselineMisses) {
  const EnvSettings s = Settings(true);
  const arm::PccModel model(s.arm);
  arm::Lengths goal_lengths;
  goal_lengths << 175, 150, 165, 158, 181, 149;
  const Eigen::Vector3d goal = model.Tip(goal_lengths);
  const ActuatedIk controllers(model, s);
  EXPECT_EQ(controllers.horizon(), 3);
  double final_error[2];
  for (int which = 0; which < 2; ++which) {
    BatchedReachEnv env(s, 1, 5);
    env.Reset(0, goal);
    std::vector<float> a(6);
    for (int t = 0; t < 300; ++t) {
      if (which == 0) {
        controllers.QuasiStaticAction(env.actuator(0), goal, a.data());
      } else {
        controllers.CompensatingAction(env.actuator(0), goal, a.data());
      }
      for (float v : a) ASSERT_LE(std::abs(v), 1.0f);
      env.Step(a);
    }
    final_error[which] = env.distances()[0];
  }
  EXPECT_LT(final_error[1], 0.5) << "compensator";
  EXPECT_GT(final_error[0], 3 * final_error[1]) << "quasi-static " << final_error[0];
}

}  // namespace
}  // namespace softarm::env
