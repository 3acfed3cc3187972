// The numbers and markdown the reports share: the held-out summary of an evaluation,
// number formatting, the arm and protocol sentences, the held-out table. Used by the
// report, policy-evaluation and robustness studies of this library.
//
// Contract: pure functions of their arguments, except WriteText, which replaces its file
// atomically and fails with the write's IoError when it cannot.
#ifndef SOFTARM_LIBS_REPORT_TABLES_H_
#define SOFTARM_LIBS_REPORT_TABLES_H_

#include <filesystem>
#include <string>

#include "libs/arm/arm_params.h"
#include "libs/env/env_settings.h"
#include "libs/eval/evaluation.h"
#include "libs/util/result.h"

namespace softarm::report {

// Aggregates over the held-out position tasks only (the paper's two targets are shown
// per task) and over all tracking tasks.
struct HeldOutSummary {
  int heldout_count = 0;
  double success_rate = 0;  // reached and held through the steady-state window
  double reached_rate = 0;  // came within the threshold at least once
  double steady_mean_mm = 0;
  double steady_p95_mm = 0;
  double steady_max_mm = 0;
  double tracking_mean_mm = 0;     // mean of the per-trajectory means
  double tracking_max_mm = 0;      // largest error of any trajectory after its settle period
  double mean_steps_to_reach = 0;  // over the reached tasks; NaN when none was reached
  int reached = 0;
  bool meets_paper_bars = false;      // the whole suite, as the evaluator judges it
  bool meets_precision_goal = false;  // eval::MeetsPrecisionGoal over the whole suite
};

HeldOutSummary Summarize(const eval::EvalReport& report);

// "1.23" (NaN and infinities print as "-"); "12.5%".
std::string Fixed(double v, int decimals = 2);
std::string Percent(double rate);

// A name as a key of the key=value output: every character but letters and digits
// becomes '_' ("IK baseline" -> "IK_baseline").
std::string KeyName(const std::string& name);

const eval::TaskResult* FindTask(const eval::EvalReport& report, const std::string& name);

std::string ArmText(const arm::ArmParams& arm);
std::string ProtocolText(const eval::EvalSettings& es, const env::EnvSettings& env);

// The held-out table: one row per named summary.
std::string SummaryHeader();
std::string SummaryRow(const std::string& name, const HeldOutSummary& s);

// Writes `text` to `path` atomically.
util::Status WriteText(const std::filesystem::path& path, const std::string& text);

}  // namespace softarm::report

#endif  // SOFTARM_LIBS_REPORT_TABLES_H_
