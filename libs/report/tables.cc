#include "libs/report/tables.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <vector>

#include "libs/util/atomic_file.h"

namespace softarm::report {
namespace {

constexpr const char* kHeldOutPrefix = "heldout_";

}  // namespace

HeldOutSummary Summarize(const eval::EvalReport& report) {
  HeldOutSummary s;
  std::vector<double> steady;
  int successes = 0, tracking = 0;
  double reach_sum = 0, tracking_sum = 0;
  for (const eval::TaskResult& r : report.tasks) {
    if (r.tracking) {
      ++tracking;
      tracking_sum += r.mean_error_mm;
      s.tracking_max_mm = std::max(s.tracking_max_mm, r.max_error_mm);
    } else if (r.name.rfind(kHeldOutPrefix, 0) == 0) {
      ++s.heldout_count;
      successes += r.success;
      steady.push_back(r.steady_state_error_mm);
      if (r.steps_to_reach > 0) {
        ++s.reached;
        reach_sum += r.steps_to_reach;
      }
    }
  }
  if (s.heldout_count > 0) {
    s.success_rate = static_cast<double>(successes) / s.heldout_count;
    s.reached_rate = static_cast<double>(s.reached) / s.heldout_count;
    double sum = 0;
    for (double v : steady) sum += v;
    s.steady_mean_mm = sum / s.heldout_count;
    s.steady_p95_mm = eval::Percentile(steady, 0.95);
    s.steady_max_mm = *std::max_element(steady.begin(), steady.end());
  }
  s.tracking_mean_mm = tracking > 0 ? tracking_sum / tracking : 0;
  s.mean_steps_to_reach = s.reached > 0 ? reach_sum / s.reached : std::nan("");
  s.meets_paper_bars = report.meets_paper_bars;
  s.meets_precision_goal =
      eval::MeetsPrecisionGoal(report.position_success_rate, report.steady_state_p95_mm,
                               report.steady_state_max_mm, report.tracking_max_mm);
  return s;
}

std::string Fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string Percent(double rate) { return Fixed(100.0 * rate, 1) + "%"; }

const eval::TaskResult* FindTask(const eval::EvalReport& report, const std::string& name) {
  for (const eval::TaskResult& r : report.tasks) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

std::string KeyName(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return out;
}

// `a` with the fields only a calibration sets at their defaults.
static arm::ArmParams CalibratedFieldsCleared(arm::ArmParams a) {
  const arm::ArmParams nominal;
  a.chamber_radius2_mm = nominal.chamber_radius2_mm;
  a.length_offset_mm = nominal.length_offset_mm;
  a.base_position_mm = nominal.base_position_mm;
  a.base_rotation_deg = nominal.base_rotation_deg;
  return a;
}

std::string ArmText(const arm::ArmParams& a) {
  return "chamber radius " + Fixed(a.chamber_radius_mm) + " mm, lengths [" +
         Fixed(a.min_length_mm) + ", " + Fixed(a.max_length_mm) + "] mm, connector " +
         Fixed(a.connector_mm) + " mm, start length " + Fixed(a.initial_length_mm) + " mm" +
         (a == CalibratedFieldsCleared(a) ? ""
                                          : " (calibrated: per-segment d, offsets, base pose)");
}

std::string ProtocolText(const eval::EvalSettings& es, const env::EnvSettings& env) {
  return "Protocol (libs/eval/evaluation.h): the arm starts straight; each position task runs " +
         std::to_string(es.position_steps) +
         " steps without exploration noise and succeeds when the tip came within " +
         Fixed(env.reward.success_threshold_mm, 1) +
         " mm and stayed there on average over the final " +
         std::to_string(es.steady_state_window) +
         " steps (the steady-state error is that mean). Tracking targets move at " +
         Fixed(es.tracking_speed_mm_per_step) + " mm/step after " +
         std::to_string(es.settle_steps) +
         " settle steps; tracking errors are taken after the settle period. Held-out targets: " +
         std::to_string(es.heldout_count) + " reachable targets drawn with seed " +
         std::to_string(es.heldout_seed) + ", never the training stream.\n";
}

std::string SummaryHeader() {
  return "| controller | held-out success | reached at least once | steady-state mean (mm) | "
         "steady-state p95 (mm) | steady-state max (mm) | tracking mean (mm) | tracking max "
         "(mm) | steps to reach (mean) | paper's bars | precision goal |\n"
         "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|\n";
}

std::string SummaryRow(const std::string& name, const HeldOutSummary& s) {
  return "| " + name + " | " + Percent(s.success_rate) + " | " + Percent(s.reached_rate) + " | " +
         Fixed(s.steady_mean_mm) + " | " + Fixed(s.steady_p95_mm) + " | " + Fixed(s.steady_max_mm) +
         " | " + Fixed(s.tracking_mean_mm) + " | " + Fixed(s.tracking_max_mm) + " | " +
         Fixed(s.mean_steps_to_reach, 1) + " | " + (s.meets_paper_bars ? "met" : "not met") +
         " | " + (s.meets_precision_goal ? "met" : "not met") + " |\n";
}

util::Status WriteText(const std::filesystem::path& path, const std::string& text) {
  return util::WriteFileAtomically(path.string(), text);
}

}  // namespace softarm::report
