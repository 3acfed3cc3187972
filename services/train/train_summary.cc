#include "services/train/train_summary.h"

#include <sstream>

namespace softarm::train {
namespace {

// Streams each value with the stream's defaults, as the summary always has (six
// significant digits for doubles).
template <class T>
std::string Line(const char* key, const T& value) {
  std::ostringstream out;
  out << key << "=" << value;
  return out.str();
}

long long Count(double v) { return static_cast<long long>(v); }

}  // namespace

std::vector<std::string> PostMortem(const PostMortemInputs& in) {
  std::vector<std::string> failures = in.child_failures;
  if (in.checkpoint_failures > 0) {
    failures.push_back("the learner could not write " +
                       std::to_string(Count(in.checkpoint_failures)) +
                       " checkpoint(s) (see logs/learner.log)");
  }
  if (in.best_write_failures > 0) {
    failures.push_back("the evaluator could not write the best policy " +
                       std::to_string(Count(in.best_write_failures)) +
                       " time(s) (see logs/evaluator.log)");
  }
  if (in.best_exists) {
    if (in.best_load_error) {
      failures.push_back("the best policy on disk does not load: " + *in.best_load_error);
    }
  } else if (!in.stopped_early) {
    // Stopped early, a run may simply not have one yet; finished, it must.
    failures.push_back("no best policy was written");
  }
  if (in.best_on_disk_version && in.best_reported_version &&
      *in.best_on_disk_version != *in.best_reported_version) {
    failures.push_back("the evaluator reported v" + std::to_string(*in.best_reported_version) +
                       " as best, but " + in.best_path + " holds v" +
                       std::to_string(*in.best_on_disk_version));
  }
  return failures;
}

Result FinalResult(StopReason reason, const std::vector<std::string>& failures) {
  return failures.empty() ? ResultOf(reason) : Result::kFailed;
}

std::vector<std::string> SummaryLines(const Summary& s) {
  std::vector<std::string> lines;
  lines.push_back(Line("result", ResultName(s.result)));
  for (const std::string& f : s.failures) lines.push_back(Line("failure", f));
  lines.push_back(Line("elapsed_s", s.elapsed_s));
  if (s.time_to_paper_bars_s)
    lines.push_back(Line("time_to_paper_bars_s", *s.time_to_paper_bars_s));
  if (s.time_to_precision_goal_s) {
    lines.push_back(Line("time_to_precision_goal_s", *s.time_to_precision_goal_s));
  }
  lines.push_back(Line("env_steps", Count(s.env_steps)));
  if (s.best) {
    const BestPolicy& b = *s.best;
    lines.push_back(Line("best_version", b.version));
    lines.push_back(Line("best_score", b.score));
    lines.push_back(Line("best_position_success", b.position_success));
    lines.push_back(Line("best_steady_state_mean_mm", b.steady_state_mean_mm));
    lines.push_back(Line("best_steady_state_max_mm", b.steady_state_max_mm));
    lines.push_back(Line("best_tracking_mean_mm", b.tracking_mean_mm));
    lines.push_back(Line("best_tracking_max_mm", b.tracking_max_mm));
  }
  lines.push_back(Line("checkpoint_failures", Count(s.checkpoint_failures)));
  lines.push_back(Line("best_policy_write_failures", Count(s.best_policy_write_failures)));
  lines.push_back(Line("restarts", s.restarts));
  lines.push_back(Line("best_policy", s.best_policy.value_or("(none)")));
  lines.push_back(Line("checkpoints", s.checkpoints));
  lines.push_back(Line("metrics_log", s.metrics_log));
  lines.push_back(Line("logs", s.logs));
  lines.push_back(Line("plots", s.plots));
  return lines;
}

int ExitCode(const Summary& summary) { return ResultExitCode(summary.result); }

}  // namespace softarm::train
