// The stop policy of `softarm train`: every combination of what the loop can observe,
// and the result and exit code each reason leads to.
#include "services/train/stop_policy.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

namespace softarm::train {
namespace {

StopRules Rules(double budget_s, std::int64_t budget_steps, bool paper_bars, bool precision) {
  return StopRules{budget_s, budget_steps, paper_bars, precision};
}

TEST(StopPolicyTest, ContinuesWhileNothingHolds) {
  RunObservation observed;
  observed.elapsed_s = 10;
  observed.env_steps = 100;
  EXPECT_EQ(DecideStop(observed, Rules(900, 1000, true, false)), StopReason::kContinue);
}

TEST(StopPolicyTest, BudgetsOfZeroNeverStopTheRun) {
  RunObservation observed;
  observed.elapsed_s = 1e9;
  observed.env_steps = 1e12;
  EXPECT_EQ(DecideStop(observed, Rules(0, 0, true, true)), StopReason::kContinue);
}

TEST(StopPolicyTest, TimeBudgetStopsAtExactlyTheBudget) {
  RunObservation observed;
  observed.elapsed_s = 29.999;
  EXPECT_EQ(DecideStop(observed, Rules(30, 0, false, false)), StopReason::kContinue);
  observed.elapsed_s = 30;
  EXPECT_EQ(DecideStop(observed, Rules(30, 0, false, false)), StopReason::kTimeBudget);
}

TEST(StopPolicyTest, EnvStepBudgetStopsAtExactlyTheBudget) {
  RunObservation observed;
  observed.env_steps = 4999;
  EXPECT_EQ(DecideStop(observed, Rules(0, 5000, false, false)), StopReason::kContinue);
  observed.env_steps = 5000;
  EXPECT_EQ(DecideStop(observed, Rules(0, 5000, false, false)), StopReason::kEnvStepBudget);
}

TEST(StopPolicyTest, PaperBarsStopOnlyWhenThePrecisionGoalIsNotTheTarget) {
  RunObservation observed;
  observed.best_meets_paper_bars = true;
  observed.best_goal_tier = 1;
  EXPECT_EQ(DecideStop(observed, Rules(0, 0, true, false)), StopReason::kPaperBars);
  EXPECT_EQ(DecideStop(observed, Rules(0, 0, true, true)), StopReason::kContinue);
  EXPECT_EQ(DecideStop(observed, Rules(0, 0, false, false)), StopReason::kContinue);
}

TEST(StopPolicyTest, PrecisionGoalNeedsTierTwoAndTheSetting) {
  RunObservation observed;
  observed.best_meets_paper_bars = true;
  observed.best_goal_tier = 1;
  EXPECT_EQ(DecideStop(observed, Rules(0, 0, false, true)), StopReason::kContinue);
  observed.best_goal_tier = 2;
  EXPECT_EQ(DecideStop(observed, Rules(0, 0, false, true)), StopReason::kPrecisionGoal);
  EXPECT_EQ(DecideStop(observed, Rules(0, 0, true, true)), StopReason::kPrecisionGoal);
  EXPECT_EQ(DecideStop(observed, Rules(0, 0, false, false)), StopReason::kContinue);
}

// Every combination of the observation's facts and the rules, against the documented
// precedence: interrupt, child failure, paper bars, precision goal, env steps, time.
TEST(StopPolicyTest, FirstRuleThatHoldsWinsOverEveryCombination) {
  std::set<StopReason> seen;
  for (int bits = 0; bits < (1 << 6); ++bits) {
    for (int tier = 0; tier <= 2; ++tier) {
      for (int steps = 0; steps < 3; ++steps) {  // budget unset, not reached, reached
        for (int seconds = 0; seconds < 3; ++seconds) {
          RunObservation o;
          o.interrupted = bits & 1;
          o.child_failed = bits & 2;
          o.best_meets_paper_bars = bits & 4;
          o.best_goal_tier = tier;
          o.env_steps = steps == 2 ? 100 : 10;
          o.elapsed_s = seconds == 2 ? 60 : 5;
          const StopRules rules =
              Rules(seconds == 0 ? 0 : 60, steps == 0 ? 0 : 100, bits & 8, bits & 16);
          StopReason want = StopReason::kContinue;
          if (o.interrupted) {
            want = StopReason::kInterrupted;
          } else if (o.child_failed) {
            want = StopReason::kChildFailed;
          } else if (o.best_meets_paper_bars && rules.stop_at_paper_bars &&
                     !rules.stop_at_precision_goal) {
            want = StopReason::kPaperBars;
          } else if (tier == 2 && rules.stop_at_precision_goal) {
            want = StopReason::kPrecisionGoal;
          } else if (steps == 2) {
            want = StopReason::kEnvStepBudget;
          } else if (seconds == 2) {
            want = StopReason::kTimeBudget;
          }
          const StopReason got = DecideStop(o, rules);
          ASSERT_EQ(got, want) << "bits " << bits << " tier " << tier << " steps " << steps
                               << " seconds " << seconds;
          seen.insert(got);
        }
      }
    }
  }
  EXPECT_EQ(seen.size(), 7u);  // every reason, kContinue included, is reachable
}

TEST(StopPolicyTest, EachReasonMapsToItsResultAndExitCode) {
  struct Case {
    StopReason reason;
    Result result;
    const char* name;
    int exit_code;
  };
  const std::vector<Case> cases = {
      {StopReason::kInterrupted, Result::kStopped, "stopped", 130},
      {StopReason::kContinue, Result::kStopped, "stopped", 130},
      {StopReason::kChildFailed, Result::kFailed, "failed", 1},
      {StopReason::kPaperBars, Result::kGoal, "goal", 0},
      {StopReason::kPrecisionGoal, Result::kGoal, "goal", 0},
      {StopReason::kEnvStepBudget, Result::kBudget, "budget", 0},
      {StopReason::kTimeBudget, Result::kBudget, "budget", 0},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(ResultOf(c.reason), c.result) << c.name;
    EXPECT_STREQ(ResultName(ResultOf(c.reason)), c.name);
    EXPECT_EQ(ResultExitCode(ResultOf(c.reason)), c.exit_code) << c.name;
  }
}

TEST(StopPolicyTest, StopMessagesSayWhyTheRunStopped) {
  EXPECT_EQ(StopMessage(StopReason::kInterrupted), "stopped by the user");
  EXPECT_EQ(StopMessage(StopReason::kChildFailed), "a process failed");
  EXPECT_EQ(StopMessage(StopReason::kPaperBars),
            "goal reached: the best policy meets the paper's bars");
  EXPECT_EQ(StopMessage(StopReason::kPrecisionGoal),
            "goal reached: the best policy meets the precision goal");
  EXPECT_EQ(StopMessage(StopReason::kEnvStepBudget), "env-step budget reached");
  EXPECT_EQ(StopMessage(StopReason::kTimeBudget), "time budget reached");
}

TEST(StopPolicyTest, RulesComeFromTheTrainSettings) {
  services::TrainServiceSettings train;
  train.budget_seconds = 12;
  train.budget_env_steps = 345;
  train.stop_at_paper_bars = false;
  train.stop_at_precision_goal = true;
  const StopRules rules = StopRulesOf(train);
  EXPECT_EQ(rules.budget_seconds, 12);
  EXPECT_EQ(rules.budget_env_steps, 345);
  EXPECT_FALSE(rules.stop_at_paper_bars);
  EXPECT_TRUE(rules.stop_at_precision_goal);
}

}  // namespace
}  // namespace softarm::train
