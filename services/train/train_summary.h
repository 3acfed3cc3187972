// What `softarm train` prints at the end, as a value: how the run ended, what went wrong,
// the times, the best policy on disk and where everything is.
//
// Contract: everything here is pure. PostMortem() lists what makes a run failed whatever
// stopped it; FinalResult() applies it; SummaryLines() renders a Summary as the
// `key=value` lines scripts read (docs/operations.md), in a fixed order, optional lines
// only when their value is known; ExitCode() follows the result (0/0/130/1).
#ifndef SOFTARM_SERVICES_TRAIN_TRAIN_SUMMARY_H_
#define SOFTARM_SERVICES_TRAIN_TRAIN_SUMMARY_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "services/train/stop_policy.h"

namespace softarm::train {

// The best policy as its file says (the report it was saved with).
struct BestPolicy {
  std::uint64_t version = 0;
  double score = 0;
  double position_success = 0;
  double steady_state_mean_mm = 0;
  double steady_state_max_mm = 0;
  double tracking_mean_mm = 0;
  double tracking_max_mm = 0;
};

// What the post-mortem looks at after the children are stopped.
struct PostMortemInputs {
  // The supervisor's lines: children it gave up on, children that ended badly on stop.
  std::vector<std::string> child_failures;
  double checkpoint_failures = 0;  // the learner's counter
  double best_write_failures = 0;  // the evaluator's counter
  std::string best_path;           // <run>/best_policy.pb
  bool best_exists = false;
  // Set when the file exists but does not load: why.
  std::optional<std::string> best_load_error;
  std::optional<std::uint64_t> best_on_disk_version;   // the file's, when it loads
  std::optional<std::uint64_t> best_reported_version;  // the evaluator's last best report
  bool stopped_early = false;  // stopped by the user: no best policy yet is no failure
};

// One line per failure, in the order the summary prints them.
std::vector<std::string> PostMortem(const PostMortemInputs& in);

// kFailed when there is any failure, else ResultOf(reason).
Result FinalResult(StopReason reason, const std::vector<std::string>& failures);

struct Summary {
  Result result = Result::kStopped;
  std::vector<std::string> failures;
  double elapsed_s = 0;
  std::optional<double> time_to_paper_bars_s;
  std::optional<double> time_to_precision_goal_s;
  double env_steps = 0;
  std::optional<BestPolicy> best;  // the file's report, when it loads and has one
  double checkpoint_failures = 0;
  double best_policy_write_failures = 0;
  int restarts = 0;
  std::optional<std::string> best_policy;  // the path, when the file loads
  std::string checkpoints;
  std::string metrics_log;
  std::string logs;
  std::string plots;
};

// "result=budget", "failure=...", "elapsed_s=12.5", ..., "plots=<run>/plots".
std::vector<std::string> SummaryLines(const Summary& summary);
int ExitCode(const Summary& summary);

}  // namespace softarm::train

#endif  // SOFTARM_SERVICES_TRAIN_TRAIN_SUMMARY_H_
