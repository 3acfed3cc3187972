#include "services/cli/eval_tables.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <utility>

#include "libs/arm/pcc_model.h"
#include "libs/plot/svg_chart.h"
#include "libs/util/atomic_file.h"

namespace softarm::cli {
namespace {

constexpr const char* kHeldOutPrefix = "heldout_";

// One arm that differs from the training arm in one parameter.
struct Variant {
  std::string parameter;  // ArmParams field name; "(training arm)" for the reference row
  double factor = 1.0;
  std::function<double&(arm::ArmParams&)> field;
};

std::vector<Variant> RobustnessVariants() {
  std::vector<Variant> out = {{"(training arm)", 1.0, {}}};
  const std::vector<std::pair<std::string, std::function<double&(arm::ArmParams&)>>> fields = {
      {"chamber_radius_mm", [](arm::ArmParams& a) -> double& { return a.chamber_radius_mm; }},
      {"connector_mm", [](arm::ArmParams& a) -> double& { return a.connector_mm; }},
      {"min_length_mm", [](arm::ArmParams& a) -> double& { return a.min_length_mm; }},
      {"max_length_mm", [](arm::ArmParams& a) -> double& { return a.max_length_mm; }},
  };
  for (const auto& [name, field] : fields) {
    for (double factor : {0.90, 0.95, 1.05, 1.10}) out.push_back({name, factor, field});
  }
  return out;
}

std::string Cell(const HeldOutSummary& s, bool with_steady = true) {
  return Percent(s.success_rate) + " / " + (with_steady ? Fixed(s.steady_mean_mm) + " / " : "") +
         Fixed(s.tracking_mean_mm);
}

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
  s.meets_precision_goal = eval::MeetsPrecisionGoal(
      report.position_success_rate, report.steady_state_max_mm, report.tracking_max_mm);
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

std::string ShellQuote(const std::string& arg) {
  const bool safe = !arg.empty() && arg.find_first_not_of(
                                        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                        "0123456789_./=:,+-@%") == std::string::npos;
  if (safe) return arg;
  std::string out = "'";
  for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string CommandLine(const std::string& command, std::span<const std::string> args) {
  std::string out = "softarm " + command;
  for (const std::string& a : args) {
    // Two appends, not " " + x: GCC 12 reports a false -Wrestrict on the latter.
    out += ' ';
    out += ShellQuote(a);
  }
  return out;
}

std::string ArmText(const arm::ArmParams& a) {
  return "chamber radius " + Fixed(a.chamber_radius_mm) + " mm, lengths [" +
         Fixed(a.min_length_mm) + ", " + Fixed(a.max_length_mm) + "] mm, connector " +
         Fixed(a.connector_mm) + " mm, start length " + Fixed(a.initial_length_mm) + " mm";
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

bool WriteTraceFigure(const std::filesystem::path& path, const std::string& title,
                      std::vector<plot::LabeledResult> runs, double threshold_mm, int settle_steps,
                      std::vector<std::string>* written) {
  std::erase_if(runs, [](const plot::LabeledResult& r) { return r.result == nullptr; });
  if (runs.empty()) return true;
  plot::TraceFigureSettings fs;
  fs.title = title;
  fs.threshold_mm = threshold_mm;
  fs.settle_steps = settle_steps;
  std::string error;
  if (!plot::WriteSvg(path.string(), plot::TraceFigure(runs, fs), &error)) {
    std::cerr << "softarm: " << error << "\n";
    return false;
  }
  written->push_back(path.filename().string());
  return true;
}

std::string RobustnessSection(const env::EnvSettings& training, const eval::Controller& policy,
                              const eval::EvalSettings& es, std::string* key_values) {
  eval::EvalSettings quiet = es;
  quiet.keep_traces = false;
  const arm::PccModel training_model(training.arm);
  std::string md = "## Robustness to model mismatch\n\n";
  md +=
      "Each row changes one parameter of the arm the actions act on (the plant) by the given "
      "factor; the training arm is " +
      ArmText(training.arm) +
      ". The targets are the same in every row (drawn on the training arm), as a user "
      "would command them. **Open loop**: the controller runs on the training model, as a "
      "schedule computed offline would, and the plant is commanded that schedule's chamber "
      "lengths, clamped to its own bounds (what the paper's open-loop control does on a "
      "physical arm). **Closed loop**: "
      "the policy observes the plant's tip error (a tip sensor); it still scales "
      "observations as in training. IK open loop plans on the training model; IK told the "
      "plant knows the changed arm and shows what is reachable at all. Cells: held-out "
      "success / steady-state mean (mm) / tracking mean (mm).\n\n";
  md +=
      "| parameter | factor | value | policy, open loop | policy, closed loop | IK, open loop | "
      "IK told the plant (success / tracking) |\n|---|---:|---:|---|---|---|---|\n";
  for (const Variant& v : RobustnessVariants()) {
    arm::ArmParams plant = training.arm;
    std::string value = "-";
    if (v.field) {
      v.field(plant) *= v.factor;
      value = Fixed(v.field(plant));
    }
    const std::string prefix = "| " + v.parameter + " | " + Fixed(v.factor) + " | " + value + " | ";
    if (auto invalid = plant.Validate()) {
      md += prefix + "invalid arm: " + *invalid + " | | | |\n";
      continue;
    }
    std::cerr << "softarm: robustness " << v.parameter << " x" << Fixed(v.factor) << "\n";
    quiet.plant_arm = plant;
    quiet.plant_feedback = false;
    const HeldOutSummary open = Summarize(eval::Evaluate(training, quiet, policy));
    const HeldOutSummary ik_open = Summarize(eval::Evaluate(
        training, quiet, eval::IkBaselineController(training_model, training.max_increment_mm)));
    quiet.plant_feedback = true;
    const HeldOutSummary closed = Summarize(eval::Evaluate(training, quiet, policy));
    const HeldOutSummary ik_told = Summarize(eval::Evaluate(
        training, quiet,
        eval::IkBaselineController(arm::PccModel(plant), training.max_increment_mm)));
    md += prefix + Cell(open) + " | " + Cell(closed) + " | " + Cell(ik_open) + " | " +
          Cell(ik_told, false) + " |\n";
    if (key_values != nullptr) {
      const std::string key = "robustness." + (v.field ? v.parameter : std::string("training")) +
                              "_x" + Fixed(v.factor) + ".";
      *key_values += key + "policy_open_success=" + Fixed(open.success_rate, 3) + "\n" + key +
                     "policy_open_steady_mean_mm=" + Fixed(open.steady_mean_mm, 3) + "\n" + key +
                     "policy_closed_success=" + Fixed(closed.success_rate, 3) + "\n" + key +
                     "policy_closed_steady_mean_mm=" + Fixed(closed.steady_mean_mm, 3) + "\n" +
                     key + "ik_open_steady_mean_mm=" + Fixed(ik_open.steady_mean_mm, 3) + "\n";
    }
  }
  md += "\nSuccess is over the " + std::to_string(es.heldout_count) +
        " held-out targets; tracking over the paper's two lines, the circle and the helix.\n";
  return md;
}

bool WriteText(const std::filesystem::path& path, const std::string& text, const std::string& who) {
  std::string error;
  if (!util::WriteFileAtomically(path.string(), text, &error)) {
    std::cerr << "softarm " << who << ": " << error << "\n";
    return false;
  }
  return true;
}

}  // namespace softarm::cli
