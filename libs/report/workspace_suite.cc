#include "libs/report/workspace_suite.h"

#include <algorithm>

#include "libs/report/tables.h"

namespace softarm::report {

eval::EvalSettings WorkspaceSuiteSettings() {
  eval::EvalSettings s;
  s.heldout_count = 100;
  s.sequence_count = 10;
  s.sequence_length = 5;
  s.sequence_hold_steps = 100;
  s.tracking_speeds = {0.5, 1.0, 2.0, 3.0};
  s.workspace_curves = 6;
  s.keep_traces = false;
  return s;
}

WorkspaceSummary SummarizeWorkspace(const eval::EvalReport& report) {
  WorkspaceSummary s;
  std::vector<double> steady;
  for (const eval::TaskResult& r : report.tasks) {
    if (r.unreachable) {
      ++s.unreachable;
      continue;
    }
    if (r.tracking) continue;
    const bool sequence = r.name.rfind("sequence_", 0) == 0;
    if (!sequence && r.name.rfind("heldout_", 0) != 0) continue;
    (sequence ? s.sequence_count : s.single_count)++;
    (sequence ? s.sequence_held : s.single_held) += r.success;
    steady.push_back(r.steady_state_error_mm);
  }
  if (!steady.empty()) {
    double sum = 0;
    for (double v : steady) sum += v;
    s.steady_mean_mm = sum / steady.size();
    s.steady_p95_mm = eval::Percentile(steady, 0.95);
    s.steady_max_mm = *std::max_element(steady.begin(), steady.end());
  }
  s.by_speed = report.by_speed;
  s.precision_goal =
      eval::MeetsPrecisionGoal(report.position_success_rate, report.steady_state_p95_mm,
                               report.steady_state_max_mm, report.tracking_max_mm);
  return s;
}

namespace {

std::string Held(int held, int count) {
  return std::to_string(held) + "/" + std::to_string(count) +
         (count > 0 ? " (" + Percent(static_cast<double>(held) / count) + ")" : "");
}

// The trajectories behind each controller's tracking maximum: the precision goal is a
// worst case, so a reader needs to see which trajectory, speed and step it came from.
std::string WorstTrackingTable(const std::vector<NamedController>& controllers,
                               const std::vector<eval::EvalReport>& reports,
                               const eval::EvalSuite& suite, std::string* kv) {
  constexpr size_t kRows = 5;
  std::string md =
      "\nThe largest tracking errors of each controller (reachable trajectories, every speed; "
      "the step counts from the end of the trajectory's settle period):\n\n| controller | "
      "trajectory | speed (mm/step) | mean (mm) | max (mm) | step of the max | steps tracked "
      "|\n|---|---|---:|---:|---:|---:|---:|\n";
  for (size_t c = 0; c < controllers.size(); ++c) {
    std::vector<const eval::TaskResult*> tracked;
    for (const eval::TaskResult& r : reports[c].tasks) {
      if (r.tracking && !r.unreachable) tracked.push_back(&r);
    }
    const size_t n = std::min(kRows, tracked.size());
    std::partial_sort(tracked.begin(), tracked.begin() + n, tracked.end(),
                      [](const eval::TaskResult* a, const eval::TaskResult* b) {
                        return a->max_error_mm > b->max_error_mm;
                      });
    for (size_t i = 0; i < n; ++i) {
      const eval::TaskResult& r = *tracked[i];
      int settle = 0, steps = 0;
      for (const env::Trajectory& t : suite.trajectories) {
        if (t.name() == r.name) {
          settle = t.settle_steps();
          steps = t.num_steps() - settle;
          break;
        }
      }
      md += "| " + controllers[c].name + " | " + r.name + " | " + Fixed(r.speed_mm_per_step, 1) +
            " | " + Fixed(r.mean_error_mm) + " | " + Fixed(r.max_error_mm) + " | " +
            std::to_string(r.max_error_step - settle) + " | " + std::to_string(steps) + " |\n";
      if (i == 0) {
        const std::string k = KeyName(controllers[c].name) + ".workspace_worst_tracking_";
        *kv += k + "task=" + r.name + "\n" + k + "max_mm=" + Fixed(r.max_error_mm, 3) + "\n" + k +
               "step=" + std::to_string(r.max_error_step - settle) + "\n";
      }
    }
  }
  return md + "\n";
}

}  // namespace

std::string WorkspaceSection(const std::vector<NamedController>& controllers,
                             const env::EnvSettings& env, const eval::EvalSettings& settings,
                             std::string* kv) {
  env::EnvSettings whole = env;
  whole.task_region.whole_arm = true;
  eval::EvalSuite suite = eval::BuildSuite(whole, settings);
  eval::MarkUnreachable(whole, settings, &suite);
  std::vector<WorkspaceSummary> rows;
  std::vector<eval::EvalReport> reports;
  for (const NamedController& c : controllers) {
    env::EnvSettings own = c.env;
    own.arm = whole.arm;
    own.task_region = whole.task_region;
    own.reward.success_threshold_mm = whole.reward.success_threshold_mm;
    reports.push_back(eval::Evaluate(own, settings, suite, c.controller));
    rows.push_back(SummarizeWorkspace(reports.back()));
  }
  std::string md = "## The whole workspace\n\n";
  md += std::to_string(settings.heldout_count) +
        " held-out targets (FK of chamber lengths uniform in the arm's whole range, seed " +
        std::to_string(settings.heldout_seed) + ") from the straight arm, " +
        std::to_string(settings.sequence_count) + " sequences of " +
        std::to_string(settings.sequence_length) + " targets each held " +
        std::to_string(settings.sequence_hold_steps) +
        " steps (the next from where the last ended), and tracking of the standard "
        "trajectories and " +
        std::to_string(settings.workspace_curves) + " random workspace curves at each speed. " +
        std::to_string(suite.unreachable.size()) +
        " tasks the IK baseline cannot do (position: not held; tracking: max error above " +
        Fixed(env.reward.success_threshold_mm, 1) +
        " mm) are unreachable and left out for every controller.\n\n";
  md +=
      "| controller | single targets held | sequence targets held | steady-state mean (mm) | "
      "p95 (mm) | max (mm) | precision goal |\n|---|---:|---:|---:|---:|---:|---|\n";
  for (size_t c = 0; c < controllers.size(); ++c) {
    const WorkspaceSummary& s = rows[c];
    md += "| " + controllers[c].name + " | " + Held(s.single_held, s.single_count) + " | " +
          Held(s.sequence_held, s.sequence_count) + " | " + Fixed(s.steady_mean_mm) + " | " +
          Fixed(s.steady_p95_mm) + " | " + Fixed(s.steady_max_mm) + " | " +
          (s.precision_goal ? "met" : "not met") + " |\n";
    const std::string k = KeyName(controllers[c].name) + ".workspace_";
    *kv += k + "single_held=" + std::to_string(s.single_held) + "/" +
           std::to_string(s.single_count) + "\n" + k +
           "sequence_held=" + std::to_string(s.sequence_held) + "/" +
           std::to_string(s.sequence_count) + "\n" + k +
           "steady_mean_mm=" + Fixed(s.steady_mean_mm, 3) + "\n" + k +
           "steady_p95_mm=" + Fixed(s.steady_p95_mm, 3) + "\n" + k +
           "steady_max_mm=" + Fixed(s.steady_max_mm, 3) + "\n";
  }
  md +=
      "\nTracking per speed (reachable trajectories; mean of the per-trajectory means, and "
      "the largest error):\n\n| speed (mm/step) | controller | trajectories | unreachable | "
      "mean (mm) | max (mm) |\n|---:|---|---:|---:|---:|---:|\n";
  for (size_t v = 0; v < rows.front().by_speed.size(); ++v) {
    for (size_t c = 0; c < controllers.size(); ++c) {
      if (v >= rows[c].by_speed.size()) continue;
      const eval::SpeedResult& s = rows[c].by_speed[v];
      md += "| " + Fixed(s.speed_mm_per_step, 1) + " | " + controllers[c].name + " | " +
            std::to_string(s.count) + " | " + std::to_string(s.unreachable) + " | " +
            Fixed(s.mean_mm) + " | " + Fixed(s.max_mm) + " |\n";
      const std::string k = KeyName(controllers[c].name) + ".workspace_tracking_" +
                            KeyName(Fixed(s.speed_mm_per_step, 1));
      *kv +=
          k + "_mean_mm=" + Fixed(s.mean_mm, 3) + "\n" + k + "_max_mm=" + Fixed(s.max_mm, 3) + "\n";
    }
  }
  md += WorstTrackingTable(controllers, reports, suite, kv);
  return md;
}

}  // namespace softarm::report
