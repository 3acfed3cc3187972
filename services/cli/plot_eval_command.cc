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

#include "libs/agent/trainer.h"
#include "libs/arm/pcc_model.h"
#include "libs/env/env_settings.h"
#include "libs/env/tasks.h"
#include "libs/eval/evaluation.h"
#include "libs/plot/eval_figures.h"
#include "libs/plot/svg_chart.h"
#include "libs/util/atomic_file.h"
#include "libs/util/flags.h"
#include "libs/wire/policy_file.h"
#include "services/cli/commands.h"
#include "services/cli/eval_tables.h"

namespace softarm::cli {
namespace {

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

constexpr const char* kHelp =
    "usage: softarm plot-eval --policy FILE --out-dir DIR [--robustness]\n\n"
    "Evaluates a policy file with the evaluation suite (the paper's two targets, the\n"
    "held-out set, the paper's two lines, a circle and a helix) next to the IK baseline and\n"
    "writes into DIR (created if missing):\n"
    "  position_<task>.svg   tip x, y, z vs target over time for the paper's targets (Fig. 2)\n"
    "  tracking_<name>.svg   the same plus error over time for each trajectory (Fig. 3)\n"
    "  summary.md            held-out and tracking table for the policy and the baseline\n"
    "  robustness.md         with --robustness: the same policy on arms whose chamber\n"
    "                        radius, connector or length bounds differ by +-5% and +-10%,\n"
    "                        open loop and closed loop, next to the IK baseline\n\n"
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
  const std::optional<wire::LoadedPolicy> loaded = wire::LoadPolicyFile(*policy_path, &error);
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
  const std::string command = CommandLine("plot-eval", args);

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
                          {{"policy", FindTask(policy, task.name)},
                           {"IK baseline", FindTask(baseline, task.name)}},
                          threshold, 0, &figures)) {
      return kExitFailure;
    }
  }
  for (const eval::TaskResult& r : policy.tasks) {
    if (!r.tracking) continue;
    if (!WriteTraceFigure(dir / ("tracking_" + r.name + ".svg"), "Tracking " + r.name,
                          {{"policy", &r}, {"IK baseline", FindTask(baseline, r.name)}}, threshold,
                          es.settle_steps, &figures)) {
      return kExitFailure;
    }
  }

  const HeldOutSummary ps = Summarize(policy);
  const HeldOutSummary bs = Summarize(baseline);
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
  if (!WriteText(dir / "summary.md", md, "plot-eval")) return kExitFailure;
  if (flags.GetBool("robustness")) {
    const std::string robustness =
        "# Robustness of " + policy_path->substr(policy_path->rfind('/') + 1) +
        "\n\nGenerated by `" + command + "`.\n\n" +
        RobustnessSection(env_settings, agent::PolicyController(loaded->actor), es, nullptr);
    if (!WriteText(dir / "robustness.md", robustness, "plot-eval")) return kExitFailure;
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
