// When `softarm train` stops: a pure function of what the supervising loop observed.
//
// Contract: DecideStop() is pure (no clock, no I/O) and total: every observation maps to
// kContinue or one reason. The first rule that holds wins, in this order: an interrupt
// (Ctrl-C/SIGTERM), a child that failed, the paper's bars (only when stop_at_paper_bars
// is on and stop_at_precision_goal off, since the precision goal overrides it), the
// precision goal (goal tier 2), the env-step budget, the time budget. A budget <= 0 is
// not set. ResultOf() maps a reason to how the run ended before the post-mortem
// (services/train/train_summary.h may still turn it into kFailed).
#ifndef SOFTARM_SERVICES_TRAIN_STOP_POLICY_H_
#define SOFTARM_SERVICES_TRAIN_STOP_POLICY_H_

#include <cstdint>
#include <string>

#include "services/common/run_config.h"

namespace softarm::train {

// One look at the run, as the supervising loop sees it.
struct RunObservation {
  double elapsed_s = 0;
  double env_steps = 0;  // over all workers
  // The best evaluation so far: eval::GoalTier (0 none, 2 the precision goal) and
  // whether it meets the paper's bars; both off while there is no best report.
  int best_goal_tier = 0;
  bool best_meets_paper_bars = false;
  bool child_failed = false;  // the supervisor gave up on a child
  bool interrupted = false;   // Ctrl-C or SIGTERM, or the app's Stop()
};

// The train.* settings the policy reads.
struct StopRules {
  double budget_seconds = 0;
  std::int64_t budget_env_steps = 0;
  bool stop_at_paper_bars = false;
  bool stop_at_precision_goal = false;
};
StopRules StopRulesOf(const services::TrainServiceSettings& train);

enum class StopReason {
  kContinue,
  kInterrupted,
  kChildFailed,
  kPaperBars,
  kPrecisionGoal,
  kEnvStepBudget,
  kTimeBudget,
};

StopReason DecideStop(const RunObservation& observed, const StopRules& rules);

// How a run ended; the summary's `result=` prints the name and the exit code follows it
// (docs/operations.md): goal 0, budget 0, stopped 130 (resumable), failed 1.
enum class Result { kGoal, kBudget, kStopped, kFailed };

// kContinue (never a final reason) maps to kStopped.
Result ResultOf(StopReason reason);
const char* ResultName(Result result);
int ResultExitCode(Result result);

// What the run prints when it stops for `reason`: "time budget reached", "goal reached:
// the best policy meets the precision goal", ...
std::string StopMessage(StopReason reason);

}  // namespace softarm::train

#endif  // SOFTARM_SERVICES_TRAIN_STOP_POLICY_H_
