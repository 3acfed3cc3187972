// The whole-workspace section of `softarm report` and `softarm plot-eval`: every
// controller (the policies and the IK baseline) on the default preset's suite over the
// arm's whole length range (held-out targets, target sequences, tracking at several
// speeds, workspace curves), side by side, with the tasks the IK baseline cannot do
// reported as unreachable and left out of every figure.
//
// Contract: runs the evaluations on the calling thread (a few seconds per controller);
// deterministic. Pure apart from that: returns markdown and appends key=value lines.
#ifndef SOFTARM_LIBS_REPORT_WORKSPACE_SUITE_H_
#define SOFTARM_LIBS_REPORT_WORKSPACE_SUITE_H_

#include <string>
#include <vector>

#include "libs/env/env_settings.h"
#include "libs/eval/evaluation.h"
#include "libs/report/speed_sweep.h"

namespace softarm::report {

// The default preset's suite settings (held-out 100, sequences, 0.5..3 mm/step).
eval::EvalSettings WorkspaceSuiteSettings();

// Aggregates of one controller on the suite.
struct WorkspaceSummary {
  int single_count = 0, single_held = 0;      // held-out targets within the threshold, held
  int sequence_count = 0, sequence_held = 0;  // sequence targets
  double steady_mean_mm = 0, steady_p95_mm = 0, steady_max_mm = 0;  // both together
  std::vector<eval::SpeedResult> by_speed;
  int unreachable = 0;
  bool precision_goal = false;
};
WorkspaceSummary SummarizeWorkspace(const eval::EvalReport& report);

// `env` gives the arm and threshold (the task region is the whole arm); each controller
// runs on its own settings otherwise (its observation layout).
std::string WorkspaceSection(const std::vector<NamedController>& controllers,
                             const env::EnvSettings& env, const eval::EvalSettings& settings,
                             std::string* key_values);

}  // namespace softarm::report

#endif  // SOFTARM_LIBS_REPORT_WORKSPACE_SUITE_H_
