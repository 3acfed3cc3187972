#include "services/train/stop_policy.h"

#include "services/common/command_line.h"

namespace softarm::train {

StopRules StopRulesOf(const services::TrainServiceSettings& train) {
  return StopRules{train.budget_seconds, train.budget_env_steps, train.stop_at_paper_bars,
                   train.stop_at_precision_goal};
}

StopReason DecideStop(const RunObservation& observed, const StopRules& rules) {
  if (observed.interrupted) return StopReason::kInterrupted;
  if (observed.child_failed) return StopReason::kChildFailed;
  if (observed.best_meets_paper_bars && rules.stop_at_paper_bars && !rules.stop_at_precision_goal) {
    return StopReason::kPaperBars;
  }
  if (observed.best_goal_tier == 2 && rules.stop_at_precision_goal) {
    return StopReason::kPrecisionGoal;
  }
  if (rules.budget_env_steps > 0 &&
      observed.env_steps >= static_cast<double>(rules.budget_env_steps)) {
    return StopReason::kEnvStepBudget;
  }
  if (rules.budget_seconds > 0 && observed.elapsed_s >= rules.budget_seconds) {
    return StopReason::kTimeBudget;
  }
  return StopReason::kContinue;
}

Result ResultOf(StopReason reason) {
  switch (reason) {
    case StopReason::kPaperBars:
    case StopReason::kPrecisionGoal:
      return Result::kGoal;
    case StopReason::kEnvStepBudget:
    case StopReason::kTimeBudget:
      return Result::kBudget;
    case StopReason::kChildFailed:
      return Result::kFailed;
    case StopReason::kContinue:
    case StopReason::kInterrupted:
      return Result::kStopped;
  }
  return Result::kFailed;
}

const char* ResultName(Result result) {
  switch (result) {
    case Result::kGoal:
      return "goal";
    case Result::kBudget:
      return "budget";
    case Result::kStopped:
      return "stopped";
    case Result::kFailed:
      return "failed";
  }
  return "failed";
}

int ResultExitCode(Result result) {
  switch (result) {
    case Result::kGoal:
    case Result::kBudget:
      return services::kExitOk;
    case Result::kStopped:
      return services::kExitStopped;
    case Result::kFailed:
      return services::kExitFailure;
  }
  return services::kExitFailure;
}

std::string StopMessage(StopReason reason) {
  switch (reason) {
    case StopReason::kContinue:
    case StopReason::kInterrupted:
      return "stopped by the user";
    case StopReason::kChildFailed:
      return "a process failed";
    case StopReason::kPaperBars:
      return "goal reached: the best policy meets the paper's bars";
    case StopReason::kPrecisionGoal:
      return "goal reached: the best policy meets the precision goal";
    case StopReason::kEnvStepBudget:
      return "env-step budget reached";
    case StopReason::kTimeBudget:
      return "time budget reached";
  }
  return "stopped by the user";
}

}  // namespace softarm::train
