// The end of `softarm train`: the post-mortem's failures, the result they lead to, and
// the summary's lines and exit code for each result.
#include "services/train/train_summary.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

namespace softarm::train {
namespace {

using Lines = std::vector<std::string>;

Summary Paths(Result result) {
  Summary s;
  s.result = result;
  s.elapsed_s = 12.5;
  s.env_steps = 4096.7;
  s.restarts = 1;
  s.checkpoints = "/runs/r/checkpoints";
  s.metrics_log = "/runs/r/metrics.jsonl";
  s.logs = "/runs/r/logs";
  s.plots = "/runs/r/plots";
  return s;
}

// The lines every summary of Paths() ends with, after `head`.
Lines EndingWithPaths(Lines head) {
  for (const char* line :
       {"checkpoint_failures=0", "best_policy_write_failures=0", "restarts=1",
        "best_policy=/runs/r/best_policy.pb", "checkpoints=/runs/r/checkpoints",
        "metrics_log=/runs/r/metrics.jsonl", "logs=/runs/r/logs", "plots=/runs/r/plots"}) {
    head.push_back(line);
  }
  return head;
}

TEST(TrainSummaryTest, GoalPrintsTheBestPolicyAndTimesAndExitsZero) {
  Summary s = Paths(Result::kGoal);
  s.time_to_paper_bars_s = 40.25;
  s.time_to_precision_goal_s = 400;
  s.best = BestPolicy{7, 0.875, 0.995, 0.4, 1.5, 0.6, 1.75};
  s.best_policy = "/runs/r/best_policy.pb";
  const Lines want = {
      "result=goal",
      "elapsed_s=12.5",
      "time_to_paper_bars_s=40.25",
      "time_to_precision_goal_s=400",
      "env_steps=4096",
      "best_version=7",
      "best_score=0.875",
      "best_position_success=0.995",
      "best_steady_state_mean_mm=0.4",
      "best_steady_state_max_mm=1.5",
      "best_tracking_mean_mm=0.6",
      "best_tracking_max_mm=1.75",
  };
  EXPECT_EQ(SummaryLines(s), EndingWithPaths(want));
  EXPECT_EQ(ExitCode(s), 0);
}

TEST(TrainSummaryTest, BudgetWithoutTimesOrReportLeavesThoseLinesOutAndExitsZero) {
  Summary s = Paths(Result::kBudget);
  s.best_policy = "/runs/r/best_policy.pb";  // a file without a report
  const Lines want = {
      "result=budget",
      "elapsed_s=12.5",
      "env_steps=4096",
  };
  EXPECT_EQ(SummaryLines(s), EndingWithPaths(want));
  EXPECT_EQ(ExitCode(s), 0);
}

TEST(TrainSummaryTest, StoppedWithoutABestPolicyPrintsNoneAndExits130) {
  const Summary s = Paths(Result::kStopped);
  const Lines lines = SummaryLines(s);
  EXPECT_EQ(lines.front(), "result=stopped");
  EXPECT_NE(std::find(lines.begin(), lines.end(), "best_policy=(none)"), lines.end());
  EXPECT_EQ(ExitCode(s), 130);
}

TEST(TrainSummaryTest, FailedListsEachFailureAfterTheResultAndExitsOne) {
  Summary s = Paths(Result::kFailed);
  s.failures = {"learner exited with status 2 (bad configuration)", "no best policy was written"};
  s.checkpoint_failures = 3;
  s.best_policy_write_failures = 2;
  const Lines lines = SummaryLines(s);
  ASSERT_GE(lines.size(), 4u);
  EXPECT_EQ(lines[0], "result=failed");
  EXPECT_EQ(lines[1], "failure=learner exited with status 2 (bad configuration)");
  EXPECT_EQ(lines[2], "failure=no best policy was written");
  EXPECT_EQ(lines[3], "elapsed_s=12.5");
  EXPECT_NE(std::find(lines.begin(), lines.end(), "checkpoint_failures=3"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "best_policy_write_failures=2"), lines.end());
  EXPECT_EQ(ExitCode(s), 1);
}

PostMortemInputs Healthy() {
  PostMortemInputs in;
  in.best_path = "/runs/r/best_policy.pb";
  in.best_exists = true;
  in.best_on_disk_version = 9;
  in.best_reported_version = 9;
  return in;
}

TEST(TrainSummaryTest, AHealthyRunHasNoFailures) {
  EXPECT_TRUE(PostMortem(Healthy()).empty());
  EXPECT_EQ(FinalResult(StopReason::kTimeBudget, {}), Result::kBudget);
  EXPECT_EQ(FinalResult(StopReason::kPrecisionGoal, {}), Result::kGoal);
  EXPECT_EQ(FinalResult(StopReason::kInterrupted, {}), Result::kStopped);
}

TEST(TrainSummaryTest, AnyFailureMakesTheRunFailedWhateverStoppedIt) {
  for (StopReason reason :
       {StopReason::kInterrupted, StopReason::kPaperBars, StopReason::kPrecisionGoal,
        StopReason::kEnvStepBudget, StopReason::kTimeBudget, StopReason::kChildFailed}) {
    EXPECT_EQ(FinalResult(reason, {"x"}), Result::kFailed);
  }
}

TEST(TrainSummaryTest, PostMortemNamesEveryProblemInOrder) {
  PostMortemInputs in = Healthy();
  in.child_failures = {"worker-0 exited with status 3 after 5 restarts"};
  in.checkpoint_failures = 2;
  in.best_write_failures = 1;
  in.best_reported_version = 11;
  const Lines want = {
      "worker-0 exited with status 3 after 5 restarts",
      "the learner could not write 2 checkpoint(s) (see logs/learner.log)",
      "the evaluator could not write the best policy 1 time(s) (see logs/evaluator.log)",
      "the evaluator reported v11 as best, but /runs/r/best_policy.pb holds v9"};
  EXPECT_EQ(PostMortem(in), want);
}

TEST(TrainSummaryTest, AMissingBestPolicyFailsAFinishedRunButNotAStoppedOne) {
  PostMortemInputs in;
  in.best_path = "/runs/r/best_policy.pb";
  EXPECT_EQ(PostMortem(in), Lines{"no best policy was written"});
  in.stopped_early = true;
  EXPECT_TRUE(PostMortem(in).empty());
}

TEST(TrainSummaryTest, ABestPolicyThatDoesNotLoadIsAFailureEvenWhenStopped) {
  PostMortemInputs in;
  in.best_path = "/runs/r/best_policy.pb";
  in.best_exists = true;
  in.best_load_error = "bad CRC";
  in.best_reported_version = 4;  // nothing to compare with: the file did not load
  in.stopped_early = true;
  EXPECT_EQ(PostMortem(in), Lines{"the best policy on disk does not load: bad CRC"});
}

}  // namespace
}  // namespace softarm::train
