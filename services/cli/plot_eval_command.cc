// `softarm plot-eval`: evaluates a policy file with the evaluation suite next to the IK
// baseline and writes the paper's figures (Fig. 2 position, Fig. 3 tracking) as SVG plus
// a markdown summary; --robustness adds a table over arms that differ from the training
// model (what docs/reproduction.md quotes).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "libs/agent/policy_file.h"
#include "libs/agent/trainer.h"
#include "libs/arm/pcc_model.h"
#include "libs/env/env_settings.h"
#include "libs/env/tasks.h"
#include "libs/eval/evaluation.h"
#include "libs/plot/eval_figures.h"
#include "libs/plot/svg_chart.h"
#include "libs/util/atomic_file.h"
#include "libs/util/flags.h"
#include "services/cli/commands.h"

namespace softarm::cli {
namespace {

constexpr const char* kHeldOutPrefix = "heldout_";

// Aggregates over the held-out position tasks only (the paper's two targets are shown
// per task) and over all tracking tasks.
struct Summary {
  int heldout_count = 0;
  double success_rate = 0;
  double steady_mean_mm = 0;
  double steady_p95_mm = 0;
  double steady_max_mm = 0;
  double tracking_mean_mm = 0;
  double tracking_max_mm = 0;
  double mean_steps_to_reach = 0;  // over the reached tasks; NaN when none was reached
  int reached = 0;
};

// Linear interpolation between order statistics, as the evaluation suite computes it.
double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

Summary Summarize(const eval::EvalReport& report) {
  Summary s;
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
    double sum = 0;
    for (double v : steady) sum += v;
    s.steady_mean_mm = sum / s.heldout_count;
    s.steady_p95_mm = Percentile(steady, 0.95);
    s.steady_max_mm = *std::max_element(steady.begin(), steady.end());
  }
  s.tracking_mean_mm = tracking > 0 ? tracking_sum / tracking : 0;
  s.mean_steps_to_reach = s.reached > 0 ? reach_sum / s.reached : std::nan("");
  return s;
}

std::string Fixed(double v, int decimals = 2) {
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

// Quotes an argument for a POSIX shell only when it needs it, so the common command
// reads as typed.
std::string ShellQuote(const std::string& arg) {
  const bool safe = !arg.empty() && arg.find_first_not_of(
                                        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                        "0123456789_./=:,+-@%") == std::string::npos;
  if (safe) return arg;
  std::string out = "'";
  for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string CommandLine(std::span<const std::string> args) {
  std::string out = "softarm plot-eval";
  for (const std::string& a : args) {
    // Two appends, not " " + x: GCC 12 reports a false -Wrestrict on the latter.
    out += ' ';
    out += ShellQuote(a);
  }
  return out;
}

std::string SummaryHeader() {
  return "| controller | held-out success | steady-state mean (mm) | steady-state p95 (mm) | "
         "steady-state max (mm) | tracking mean (mm) | tracking max (mm) | steps to reach "
         "(mean) |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
}

std::string SummaryRow(const std::string& name, const Summary& s) {
  return "| " + name + " | " + Percent(s.success_rate) + " | " + Fixed(s.steady_mean_mm) + " | " +
         Fixed(s.steady_p95_mm) + " | " + Fixed(s.steady_max_mm) + " | " +
         Fixed(s.tracking_mean_mm) + " | " + Fixed(s.tracking_max_mm) + " | " +
         Fixed(s.mean_steps_to_reach, 1) + " |\n";
}

// "| success | steps to reach | steady-state | final" cells of a position task.
std::string PositionCells(const eval::TaskResult* r) {
  if (r == nullptr) return "- | - | - | -";
  return std::string(r->success ? "yes" : "no") + " | " +
         (r->steps_to_reach > 0 ? std::to_string(r->steps_to_reach) : std::string("never")) +
         " | " + Fixed(r->steady_state_error_mm) + " | " + Fixed(r->final_error_mm);
}

// "| mean | max | final" cells of a tracking task.
std::string TrackingCells(const eval::TaskResult* r) {
  if (r == nullptr) return "- | - | -";
  return Fixed(r->mean_error_mm) + " | " + Fixed(r->max_error_mm) + " | " +
         Fixed(r->final_error_mm);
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
         " mm and stayed there on average over the "
         "final " +
         std::to_string(es.steady_state_window) +
         " steps (the steady-state error is that mean). Tracking targets move at " +
         Fixed(es.tracking_speed_mm_per_step) + " mm/step after " +
         std::to_string(es.settle_steps) +
         " settle steps; tracking errors are taken after the settle period. Held-out targets: " +
         std::to_string(es.heldout_count) + " reachable targets drawn with seed " +
         std::to_string(es.heldout_seed) + ", never the training stream.\n";
}

bool WriteTraceFigure(const std::filesystem::path& path, const std::string& title,
                      const eval::TaskResult* policy, const eval::TaskResult* baseline,
                      double threshold_mm, int settle_steps, std::vector<std::string>* written) {
  if (policy == nullptr) return true;
  std::vector<plot::LabeledResult> runs = {{"policy", policy}};
  if (baseline != nullptr) runs.push_back({"IK baseline", baseline});
  plot::TraceFigureSettings fs;
  fs.title = title;
  fs.threshold_mm = threshold_mm;
  fs.settle_steps = settle_steps;
  std::string error;
  if (!plot::WriteSvg(path.string(), plot::TraceFigure(runs, fs), &error)) {
    std::cerr << "softarm plot-eval: " << error << "\n";
    return false;
  }
  written->push_back(path.filename().string());
  return true;
}

// One arm that differs from the training model in one parameter.
struct Variant {
  std::string parameter;  // ArmParams field name
  double factor;
  std::function<double&(arm::ArmParams&)> field;
};

std::vector<Variant> RobustnessVariants() {
  std::vector<Variant> out;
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

// Writes DIR/robustness.md: the policy (observations still scaled as in training) and the
// IK baseline on arms that differ from the model both were built for.
bool WriteRobustness(const std::filesystem::path& dir, const agent::LoadedPolicy& loaded,
                     const eval::EvalSettings& es, const std::string& command) {
  eval::EvalSettings quiet = es;
  quiet.keep_traces = false;
  const arm::PccModel training_model(loaded.env.arm);
  std::string md = "# Robustness to model mismatch\n\nGenerated by `" + command + "`.\n\n";
  md +=
      "Each row evaluates the policy on an arm whose parameter differs from the training "
      "model (" +
      ArmText(loaded.env.arm) +
      ") by the given factor, one parameter at a "
      "time. The policy still sees observations computed with the training scaling "
      "(error scale " +
      Fixed(loaded.env.observation.error_scale, 4) +
      " /mm) and moves "
      "chambers by the training increment (" +
      Fixed(loaded.env.max_increment_mm) +
      " mm per unit); it reads the tip error, so it closes the loop on the true arm. "
      "The IK baseline (training model) plans with the model it was given, as any "
      "model-based controller would; the IK baseline (true model) is told the changed "
      "arm and shows what is achievable. Held-out targets are drawn on each changed arm, "
      "so every one is reachable; the paper's fixed trajectories may leave a shrunken "
      "workspace (visible in the oracle's tracking error). The task region is clipped "
      "to changed length bounds.\n\n";
  md +=
      "| parameter | factor | value | policy success | policy steady-state mean (mm) | "
      "policy tracking mean (mm) | policy tracking max (mm) | IK (training model) success | "
      "IK (training model) tracking mean (mm) | IK (true model) success | IK (true model) "
      "tracking mean (mm) |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::vector<Variant> variants = RobustnessVariants();
  variants.insert(variants.begin(), Variant{"(training model)", 1.0, {}});
  for (const Variant& v : variants) {
    env::EnvSettings e = loaded.env;
    std::string value = "-";
    if (v.field) {
      v.field(e.arm) *= v.factor;
      value = Fixed(v.field(e.arm));
      e.task_region.min_length_mm = std::max(e.task_region.min_length_mm, e.arm.min_length_mm);
      e.task_region.max_length_mm = std::min(e.task_region.max_length_mm, e.arm.max_length_mm);
    }
    const std::string prefix = "| " + v.parameter + " | " + Fixed(v.factor) + " | " + value + " | ";
    if (auto invalid = e.Validate()) {
      md += prefix + "invalid arm: " + *invalid + " | | | | | | | |\n";
      continue;
    }
    std::cerr << "softarm plot-eval: robustness " << v.parameter << " x" << Fixed(v.factor) << "\n";
    const Summary policy =
        Summarize(eval::Evaluate(e, quiet, agent::PolicyController(loaded.actor)));
    const Summary ik_training = Summarize(
        eval::Evaluate(e, quiet, eval::IkBaselineController(training_model, e.max_increment_mm)));
    const Summary ik_true = Summarize(eval::Evaluate(
        e, quiet, eval::IkBaselineController(arm::PccModel(e.arm), e.max_increment_mm)));
    md += prefix + Percent(policy.success_rate) + " | " + Fixed(policy.steady_mean_mm) + " | " +
          Fixed(policy.tracking_mean_mm) + " | " + Fixed(policy.tracking_max_mm) + " | " +
          Percent(ik_training.success_rate) + " | " + Fixed(ik_training.tracking_mean_mm) + " | " +
          Percent(ik_true.success_rate) + " | " + Fixed(ik_true.tracking_mean_mm) + " |\n";
  }
  md += "\nSuccess is over the " + std::to_string(es.heldout_count) +
        " held-out targets; tracking over the paper's two lines, the circle and the helix.\n";
  std::string error;
  if (!util::WriteFileAtomically((dir / "robustness.md").string(), md, &error)) {
    std::cerr << "softarm plot-eval: " << error << "\n";
    return false;
  }
  return true;
}

constexpr const char* kHelp =
    "usage: softarm plot-eval --policy FILE --out-dir DIR [--robustness]\n\n"
    "Evaluates a policy file with the evaluation suite (the paper's two targets, the\n"
    "held-out set, the paper's two lines, a circle and a helix) next to the IK baseline and\n"
    "writes into DIR (created if missing):\n"
    "  position_<task>.svg   tip x, y, z vs target over time for the paper's targets (Fig. 2)\n"
    "  tracking_<name>.svg   the same plus error over time for each trajectory (Fig. 3)\n"
    "  summary.md            held-out and tracking table for the policy and the baseline\n"
    "  robustness.md         with --robustness: the same policy on arms whose chamber\n"
    "                        radius, connector or length bounds differ by +-5% and +-10%\n\n"
    "Exit codes: 0 ok, 1 unreadable policy file or unwritable output, 2 usage error.\n\n"
    "flags:\n";

}  // namespace

int RunPlotEvalCommand(std::span<const std::string> args) {
  util::Flags flags;
  flags.Add("policy", "FILE", "policy file (softarm.proto.PolicyFile) to evaluate")
      .Add("out-dir", "DIR", "folder for the figures and tables")
      .AddBool("robustness", "also evaluate on mismatched arms (robustness.md)")
      .AddBool("help", "show this help");
  try {
    flags.Parse(args);
  } catch (const util::FlagError& e) {
    std::cerr << "softarm plot-eval: " << e.what() << "\n";
    return kExitUsage;
  }
  if (flags.GetBool("help")) {
    std::cout << kHelp << flags.Help();
    return kExitOk;
  }
  if (!flags.positionals().empty()) {
    std::cerr << "softarm plot-eval: unexpected argument '" << flags.positionals()[0]
              << "' (see --help)\n";
    return kExitUsage;
  }
  const std::optional<std::string> policy_path = flags.Get("policy");
  const std::optional<std::string> out_dir = flags.Get("out-dir");
  if (!policy_path || !out_dir) {
    std::cerr << "softarm plot-eval: " << (policy_path ? "--out-dir DIR" : "--policy FILE")
              << " is required (see --help)\n";
    return kExitUsage;
  }
  std::string error;
  const std::optional<agent::LoadedPolicy> loaded = agent::LoadPolicyFile(*policy_path, &error);
  if (!loaded) {
    std::cerr << "softarm plot-eval: --policy: " << error << "\n";
    return kExitFailure;
  }
  const std::filesystem::path dir(*out_dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    std::cerr << "softarm plot-eval: --out-dir: cannot create folder " << dir.string() << ": "
              << (ec ? ec.message() : "not a folder") << "\n";
    return kExitFailure;
  }
  const std::string command = CommandLine(args);

  const env::EnvSettings& env_settings = loaded->env;
  const eval::EvalSettings es;
  const arm::PccModel model(env_settings.arm);
  const eval::EvalReport policy =
      eval::Evaluate(env_settings, es, agent::PolicyController(loaded->actor));
  const eval::EvalReport baseline = eval::Evaluate(
      env_settings, es, eval::IkBaselineController(model, env_settings.max_increment_mm));
  const double threshold = env_settings.reward.success_threshold_mm;

  std::vector<std::string> figures;
  for (const env::PositionTask& task : env::PaperPositionTasks()) {
    char title[128];
    std::snprintf(title, sizeof(title), "Position task %s: target (%g, %g, %g) mm",
                  task.name.c_str(), task.target.x(), task.target.y(), task.target.z());
    if (!WriteTraceFigure(dir / ("position_" + task.name + ".svg"), title,
                          FindTask(policy, task.name), FindTask(baseline, task.name), threshold, 0,
                          &figures)) {
      return kExitFailure;
    }
  }
  for (const eval::TaskResult& r : policy.tasks) {
    if (!r.tracking) continue;
    if (!WriteTraceFigure(dir / ("tracking_" + r.name + ".svg"), "Tracking " + r.name, &r,
                          FindTask(baseline, r.name), threshold, es.settle_steps, &figures)) {
      return kExitFailure;
    }
  }

  const Summary ps = Summarize(policy);
  const Summary bs = Summarize(baseline);
  std::string md = "# Evaluation of " + policy_path->substr(policy_path->rfind('/') + 1) + "\n\n";
  md += "Generated by `" + command + "`.\n\n";
  const proto::PolicyFile& file = loaded->file;
  md += "Policy: run `" + (file.run_id().empty() ? std::string("-") : file.run_id()) +
        "`, policy version " + std::to_string(file.policy_version()) + ", " +
        std::to_string(file.updates()) + " updates. Arm: " + ArmText(env_settings.arm) +
        "; observation error scale " + Fixed(env_settings.observation.error_scale, 4) +
        " /mm; one action unit = " + Fixed(env_settings.max_increment_mm) + " mm.\n\n";
  md += ProtocolText(es, env_settings) + "\n";
  md += "## Held-out set and tracking\n\n" + SummaryHeader() + SummaryRow("policy", ps) +
        SummaryRow("IK baseline", bs) + "\n";
  md +=
      "Steps to reach: mean first step within the threshold over the held-out targets "
      "reached (policy " +
      std::to_string(ps.reached) + "/" + std::to_string(ps.heldout_count) + ", IK baseline " +
      std::to_string(bs.reached) + "/" + std::to_string(bs.heldout_count) +
      "). Tracking: mean of the per-trajectory mean "
      "errors, and the largest error of any trajectory.\n\n";
  md +=
      "## The paper's position targets (Fig. 2)\n\n"
      "| task | target (mm) | policy success | policy steps to reach | policy steady-state "
      "(mm) | policy final (mm) | IK success | IK steps to reach | IK steady-state (mm) | "
      "IK final (mm) |\n|---|---|---|---:|---:|---:|---|---:|---:|---:|\n";
  for (const env::PositionTask& task : env::PaperPositionTasks()) {
    char target[64];
    std::snprintf(target, sizeof(target), "(%g, %g, %g)", task.target.x(), task.target.y(),
                  task.target.z());
    md += "| " + task.name + " | " + target + " | " + PositionCells(FindTask(policy, task.name)) +
          " | " + PositionCells(FindTask(baseline, task.name)) + " |\n";
  }
  md +=
      "\n## Tracking (Fig. 3)\n\nErrors after the settle period.\n\n"
      "| trajectory | policy mean (mm) | policy max (mm) | policy final (mm) | IK mean (mm) | "
      "IK max (mm) | IK final (mm) |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const eval::TaskResult& r : policy.tasks) {
    if (!r.tracking) continue;
    md += "| " + r.name + " | " + TrackingCells(&r) + " | " +
          TrackingCells(FindTask(baseline, r.name)) + " |\n";
  }
  md +=
      "\n## Suite score\n\nThe evaluation suite's score over all its tasks (100 x position "
      "success rate - steady-state mean - tracking mean; the paper's two targets included) "
      "and whether every paper bar is met (position within 5 mm with steady-state <= 3 mm, "
      "tracking <= 5 mm).\n\n| controller | score | position success (all) | meets paper "
      "bars |\n|---|---:|---:|---|\n";
  md += "| policy | " + Fixed(policy.score) + " | " + Percent(policy.position_success_rate) +
        " | " + (policy.meets_paper_bars ? "yes" : "no") + " |\n";
  md += "| IK baseline | " + Fixed(baseline.score) + " | " +
        Percent(baseline.position_success_rate) + " | " +
        (baseline.meets_paper_bars ? "yes" : "no") + " |\n\n## Figures\n\n";
  for (const std::string& f : figures) md += "- [" + f + "](" + f + ")\n";
  if (flags.GetBool("robustness")) md += "- [robustness.md](robustness.md)\n";
  if (!util::WriteFileAtomically((dir / "summary.md").string(), md, &error)) {
    std::cerr << "softarm plot-eval: " << error << "\n";
    return kExitFailure;
  }
  if (flags.GetBool("robustness") && !WriteRobustness(dir, *loaded, es, command)) {
    return kExitFailure;
  }
  std::cout << "wrote " << figures.size() << " figures and summary.md"
            << (flags.GetBool("robustness") ? " and robustness.md" : "") << " to " << dir.string()
            << "\n";
  std::cout << "policy: held_out_success=" << Fixed(ps.success_rate, 3)
            << " steady_state_mean_mm=" << Fixed(ps.steady_mean_mm, 3)
            << " tracking_mean_mm=" << Fixed(ps.tracking_mean_mm, 3)
            << " score=" << Fixed(policy.score, 3) << "\n";
  return kExitOk;
}

}  // namespace softarm::cli
