#include "libs/env/reach_env.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "libs/env/reward.h"

namespace softarm::env {
namespace {

TEST(RewardTest, MissBranchMatchesHandComputedValue) {
  const RewardSettings s;
  const double action[6] = {1, -0.5, 0, 0.25, 0, -1};  // sum |a| = 2.75
  // err = (30, -40, 0): err_d = 50, sum |err_axis| = 70.
  const RewardResult r = ComputeReward(s, 30.0, -40.0, 0.0, action);
  EXPECT_FALSE(r.success);
  EXPECT_NEAR(r.reward, -0.001 * 50 - 0.05 * 2.75 - 0.0003 * 70, 1e-12);
  EXPECT_NEAR(r.reward, -0.2085, 1e-12);
}

TEST(RewardTest, SuccessBranchMatchesHandComputedValue) {
  const RewardSettings s;
  const double action[6] = {0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  const RewardResult r = ComputeReward(s, 3.0, 4.0, 0.0, action);  // err_d = 5: on the edge
  EXPECT_TRUE(r.success);
  EXPECT_NEAR(r.reward, 500 - 0.05 * 0.6, 1e-12);
  const RewardResult just_out = ComputeReward(s, 3.0, 4.0001, 0.0, action);
  EXPECT_FALSE(just_out.success);
  EXPECT_LT(just_out.reward, 0.0);
}

TEST(RewardTest, BoundPenaltyIsZeroInsideTheMarginAndRisesQuadraticallyToTheBound) {
  RewardSettings s;
  const double interior[6] = {160, 130, 190, 125, 195, 150};  // every gap >= 5 mm
  EXPECT_EQ(BoundPenalty(s, interior, 120, 200), 0.0);        // off by default
  s.bound_coeff = 0.1;
  s.bound_margin_mm = 5.0;
  EXPECT_EQ(BoundPenalty(s, interior, 120, 200), 0.0);
  // 200 (gap 0: depth 1), 120 (depth 1), 197.5 (depth 0.5), 121 (depth 0.8), two inside.
  const double near[6] = {200, 120, 197.5, 121, 160, 180};
  EXPECT_NEAR(BoundPenalty(s, near, 120, 200), 0.1 * (1 + 1 + 0.25 + 0.64), 1e-12);
  s.bound_margin_mm = 0.0;  // either setting at 0 turns it off
  EXPECT_EQ(BoundPenalty(s, near, 120, 200), 0.0);
}

TEST(ReachEnvTest, BatchedRewardSubtractsTheBoundPenaltyOfTheLengthsReached) {
  EnvSettings settings;
  settings.reward.bound_coeff = 0.3;
  settings.reward.bound_margin_mm = 6.0;
  BatchedReachEnv env(settings, 8, 4);
  std::vector<float> actions(8 * 6);
  int penalised = 0;
  for (int step = 0; step < 60; ++step) {
    // Every chamber driven to its upper bound and held there, from straight (160 mm).
    std::fill(actions.begin(), actions.end(), 1.0f);
    env.Step(actions);
    for (int e = 0; e < 8; ++e) {
      const Eigen::Vector3d err = env.target(e) - env.tip(e);
      double act_mm[6];
      std::fill_n(act_mm, 6, settings.max_increment_mm);
      const arm::Lengths l = env.lengths(e);
      const double bound = BoundPenalty(settings.reward, l.data(), settings.arm.min_length_mm,
                                        settings.arm.max_length_mm);
      const RewardResult r = ComputeReward(settings.reward, err.x(), err.y(), err.z(), act_mm);
      EXPECT_NEAR(env.rewards()[e], r.reward - bound, 1e-4 * std::max(1.0, std::abs(r.reward)));
      penalised += bound > 0;
    }
    env.ResetFinished();
  }
  EXPECT_GT(penalised, 0);  // the lengths reached the margin
}

TEST(ReachEnvTest, BatchedRewardEqualsTheRewardFunction) {
  EnvSettings settings;
  settings.max_increment_mm = 0.7;  // so that the mm scaling of the action term shows
  BatchedReachEnv env(settings, 32, 3);
  SplitMix64 rng(5);
  std::vector<float> actions(32 * 6);
  int successes = 0;
  for (int step = 0; step < 300; ++step) {
    for (float& a : actions) a = static_cast<float>(rng.Uniform() * 2.4 - 1.2);
    if (step % 7 == 0) {
      for (int e = 0; e < 32; e += 3) env.Reset(e, env.tip(e) + Eigen::Vector3d(0.5, 0, 0));
    }
    env.Step(actions);
    for (int e = 0; e < 32; ++e) {
      const Eigen::Vector3d err = env.target(e) - env.tip(e);
      double act_mm[6];
      for (int k = 0; k < 6; ++k) act_mm[k] = std::clamp(actions[e * 6 + k], -1.0f, 1.0f) * 0.7;
      const RewardResult r = ComputeReward(settings.reward, err.x(), err.y(), err.z(), act_mm);
      EXPECT_NEAR(env.rewards()[e], r.reward, 1e-4 * std::max(1.0, std::abs(r.reward)));
      EXPECT_EQ(env.terminated()[e] != 0, r.success);
      EXPECT_NEAR(env.distances()[e], err.norm(), 1e-9);
      successes += r.success;
    }
    env.ResetFinished();
  }
  EXPECT_GT(successes, 0);  // both branches were exercised
}

TEST(ReachEnvTest, ObservationIsScaledErrorAndPreviousAction) {
  EnvSettings settings;
  BatchedReachEnv env(settings, 1, 1);
  env.Reset(0, {162, 72, 307});
  auto obs = env.observations();
  EXPECT_FLOAT_EQ(obs[0], 162 * 0.05);
  EXPECT_FLOAT_EQ(obs[1], 72 * 0.05);
  EXPECT_FLOAT_EQ(obs[2], (307 - 340) * 0.05);
  for (int k = 3; k < 9; ++k) EXPECT_EQ(obs[k], 0.0f);
  const std::vector<float> action = {0.5f, -0.25f, 0, 0, 1, -1};
  env.Step(action);
  const Eigen::Vector3d err = env.target(0) - env.tip(0);
  for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(env.observations()[k], float(err[k] * 0.05));
  for (int k = 0; k < 6; ++k) EXPECT_EQ(env.observations()[3 + k], action[k]);
  EXPECT_EQ(
      std::memcmp(env.observations().data(), env.next_observations().data(), 9 * sizeof(float)), 0);
}

TEST(ReachEnvTest, ClampsActionsAndLengths) {
  EnvSettings settings;
  BatchedReachEnv env(settings, 1, 1);
  env.Reset(0, {0, 0, 100});
  const std::vector<float> too_big = {5, -5, 1, -1, 0.5f, 2};
  env.Step(too_big);
  arm::Lengths expected;
  expected << 161, 159, 161, 159, 160.5, 161;
  EXPECT_NEAR((env.lengths(0) - expected).norm(), 0, 1e-12);
  EXPECT_EQ(env.observations()[3], 1.0f);  // the applied (clipped) action
  EXPECT_EQ(env.observations()[4], -1.0f);
  // Push every chamber to its upper bound and beyond.
  const std::vector<float> up(6, 1.0f);
  for (int i = 0; i < 60; ++i) env.Step(up);
  EXPECT_NEAR((env.lengths(0) - arm::Lengths::Constant(200)).norm(), 0, 1e-12);
  EXPECT_NEAR(env.tip(0).z(), 420.0, 1e-9);
}

TEST(ReachEnvTest, NonFiniteActionsAreAppliedAsZeroAndCounted) {
  BatchedReachEnv env(EnvSettings(), 1, 1);
  const std::vector<float> bad = {NAN, INFINITY, 0, 0, 0, 0};
  env.Step(bad);
  EXPECT_EQ(env.nonfinite_actions(), 2u);
  EXPECT_TRUE(env.lengths(0).allFinite());
  EXPECT_NEAR((env.lengths(0) - arm::Lengths::Constant(160)).norm(), 0, 1e-12);
  for (float v : env.observations()) EXPECT_TRUE(std::isfinite(v));
}

TEST(ReachEnvTest, ReachingTerminatesAndIsNotTruncation) {
  BatchedReachEnv env(EnvSettings(), 1, 1);
  env.Reset(0, {0, 0, 342});  // 2 mm above the start: one step of chamber growth reaches it
  const std::vector<float> up(6, 0.5f);  // +0.5 mm each: tip rises 1 mm
  env.Step(up);
  EXPECT_TRUE(env.terminated()[0]);
  EXPECT_FALSE(env.truncated()[0]);
  EXPECT_NEAR(env.rewards()[0], 500 - 0.05 * 3.0, 1e-4);
  EXPECT_EQ(env.ResetFinished(), 1);
  EXPECT_EQ(env.step_count(0), 0);
  EXPECT_EQ(env.episode_index(0), 3u);  // construction, Reset(target), ResetFinished
}

TEST(ReachEnvTest, TruncatesAtMaxStepsWithoutTerminating) {
  EnvSettings settings;
  settings.max_steps = 5;
  BatchedReachEnv env(settings, 2, 1);
  env.Reset(0, {150, 150, 250});
  env.Reset(1, {-150, 150, 250});
  const std::vector<float> idle(12, 0.0f);
  for (int i = 0; i < 4; ++i) {
    env.Step(idle);
    EXPECT_FALSE(env.truncated()[0]);
  }
  env.Step(idle);
  for (int e = 0; e < 2; ++e) {
    EXPECT_TRUE(env.truncated()[e]);
    EXPECT_FALSE(env.terminated()[e]);
  }
  EXPECT_EQ(env.ResetFinished(), 2);
}

TEST(ReachEnvTest, HoldVariantKeepsGoingAfterReaching) {
  EnvSettings settings;
  settings.terminate_on_success = false;
  BatchedReachEnv env(settings, 1, 1);
  env.Reset(0, {0, 0, 341});
  const std::vector<float> idle(6, 0.0f);
  env.Step(idle);
  EXPECT_FALSE(env.terminated()[0]);
  EXPECT_NEAR(env.rewards()[0], 500, 1e-4);  // success reward, episode continues
}

TEST(ReachEnvTest, SameSeedSameTrajectoryBitForBit) {
  auto run = [](uint64_t seed, int num_envs) {
    BatchedReachEnv env(EnvSettings(), num_envs, seed);
    SplitMix64 rng(99);
    std::vector<float> actions(num_envs * 6);
    std::vector<float> trace;
    for (int step = 0; step < 600; ++step) {
      for (float& a : actions) a = static_cast<float>(rng.Uniform() * 2 - 1);
      env.Step(actions);
      trace.insert(trace.end(), env.next_observations().begin(), env.next_observations().end());
      trace.insert(trace.end(), env.rewards().begin(), env.rewards().end());
      env.ResetFinished();
    }
    return trace;
  };
  const auto a = run(42, 8);
  const auto b = run(42, 8);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
  const auto c = run(43, 8);
  EXPECT_NE(std::memcmp(a.data(), c.data(), a.size() * sizeof(float)), 0);
}

TEST(ReachEnvTest, EnvStreamDoesNotDependOnBatchSize) {
  BatchedReachEnv small(EnvSettings(), 2, 7);
  BatchedReachEnv large(EnvSettings(), 16, 7);
  for (int e = 0; e < 2; ++e) {
    EXPECT_EQ(small.target(e), large.target(e));
    EXPECT_EQ(small.rng_state(e), large.rng_state(e));
  }
}

TEST(ReachEnvTest, InvalidSettingsNameTheKey) {
  EnvSettings s;
  s.task_region.max_length_mm = 210;
  try {
    BatchedReachEnv env(s, 1, 1);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("env.task.max_length_mm"), std::string::npos);
  }
  s = EnvSettings();
  s.max_steps = 0;
  EXPECT_NE(s.Validate()->find("env.max_steps"), std::string::npos);
}

TEST(ReachEnvTest, AMeasuredTipFeedsTheObservationUntilTheNextStep) {
  BatchedReachEnv env(EnvSettings(), 2, 3);
  const Eigen::Vector3d target(40, 60, 330);
  env.Reset(0, target);
  env.Reset(1, target);
  const std::vector<float> before(env.observations().begin(), env.observations().end());
  const Eigen::Vector3d measured = env.tip(0) + Eigen::Vector3d(2.0, -1.0, 0.5);
  env.SetMeasuredTip(0, measured);
  EXPECT_EQ(env.tip(0), measured);
  EXPECT_DOUBLE_EQ(env.distances()[0], (target - measured).norm());
  const int dim = env.obs_dim();
  const double scale = env.settings().observation.error_scale;
  // The error block is (target - measured tip) * error_scale.
  const int error = BlockOffset(env.settings().observation, ObsBlock::kError);
  ASSERT_GE(error, 0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(env.observations()[error + k], (target[k] - measured[k]) * scale, 1e-5);
  }
  // The other env is untouched, and so is the previous action of this one.
  for (int i = 0; i < dim; ++i) EXPECT_EQ(env.observations()[dim + i], before[dim + i]);
  const int action = BlockOffset(env.settings().observation, ObsBlock::kPreviousAction);
  if (action >= 0) {
    for (int i = 0; i < kActionDim; ++i) {
      EXPECT_EQ(env.observations()[action + i], before[action + i]);
    }
  }
  // The next step computes the model's tip again.
  const std::vector<float> zero(2 * kActionDim, 0.0f);
  env.Step(zero);
  EXPECT_LT((env.tip(0) - env.model().Tip(env.lengths(0))).norm(), 1e-6);
}

}  // namespace
}  // namespace softarm::env
