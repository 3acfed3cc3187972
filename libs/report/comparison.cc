#include "libs/report/comparison.h"

#include <cstdio>

#include "libs/arm/pcc_model.h"
#include "libs/env/tasks.h"
#include "libs/plot/svg_chart.h"
#include "libs/report/paper_figures.h"
#include "libs/report/speed_sweep.h"
#include "libs/report/tables.h"
#include "libs/report/workspace_suite.h"

namespace softarm::report {
namespace {

bool SameArm(const arm::ArmParams& a, const arm::ArmParams& b) {
  arm::ArmParams start_ignored = b;  // the start length is not part of the arm
  start_ignored.initial_length_mm = a.initial_length_mm;
  return a == start_ignored;
}

// Every run is scored on the main run's environment (arm, threshold, task region); each
// policy still scales its observations as it was trained to. The IK baseline comes last.
std::vector<NamedController> Controllers(const std::vector<ComparedRun>& runs,
                                         const Progress& progress) {
  const env::EnvSettings& env = runs.front().env;
  std::vector<NamedController> controllers;
  for (const ComparedRun& r : runs) {
    if (!SameArm(r.env.arm, env.arm) && progress) {
      progress("--run " + r.name + " was trained on another arm than " + runs.front().name +
               "; its policy is compared on " + runs.front().name + "'s arm");
    }
    env::EnvSettings own = r.env;
    own.arm = env.arm;
    own.reward.success_threshold_mm = env.reward.success_threshold_mm;
    own.task_region = env.task_region;
    controllers.push_back({r.name, r.policy, own});
  }
  const arm::PccModel model(env.arm);
  controllers.push_back(
      {"IK baseline", eval::IkBaselineController(model, env.max_increment_mm), env});
  return controllers;
}

std::string RunsSection(const std::vector<ComparedRun>& runs, std::string* kv) {
  std::string md =
      "## Runs\n\n| run | preset | hold variant | wall time (s) | env steps | updates | "
      "evaluations | first meets the paper's bars (s) | first meets the precision goal (s) | "
      "best policy version |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const ComparedRun& r : runs) {
    const TrainingHistory& h = r.history;
    const double bars = FirstTime(h, &CurvePoint::paper_bars);
    const double precise = FirstTime(h, &CurvePoint::precision_goal);
    md += "| " + r.name + " | " + r.preset + " | " + r.hold + " | " + Fixed(h.wall_s, 0) + " | " +
          Fixed(h.env_steps, 0) + " | " + Fixed(h.updates, 0) + " | " +
          std::to_string(h.curve.size()) + " | " + Fixed(bars, 0) + " | " + Fixed(precise, 0) +
          " | " + std::to_string(r.policy_version) + " |\n";
    const std::string k = KeyName(r.name) + ".";
    *kv += k + "wall_s=" + Fixed(h.wall_s, 0) + "\n" + k + "env_steps=" + Fixed(h.env_steps, 0) +
           "\n" + k + "updates=" + Fixed(h.updates, 0) + "\n" + k +
           "time_to_paper_bars_s=" + Fixed(bars, 0) + "\n" + k +
           "time_to_precision_goal_s=" + Fixed(precise, 0) + "\n";
  }
  md +=
      "\nTimes are seconds since the run's first logged message (metrics.jsonl); the "
      "evaluator scores every k-th published policy, so a goal is met a little before it "
      "is seen.\n\n";
  return md;
}

std::string HeldOutSection(const std::vector<NamedController>& controllers,
                           const std::vector<eval::EvalReport>& reports, std::string* kv) {
  std::string md = "## Held-out set\n\n" + SummaryHeader();
  for (size_t c = 0; c < controllers.size(); ++c) {
    const HeldOutSummary s = Summarize(reports[c]);
    md += SummaryRow(controllers[c].name, s);
    const std::string k = KeyName(controllers[c].name) + ".";
    *kv += k + "heldout_success=" + Fixed(s.success_rate, 3) + "\n" + k +
           "heldout_reached=" + Fixed(s.reached_rate, 3) + "\n" + k +
           "steady_mean_mm=" + Fixed(s.steady_mean_mm, 3) + "\n" + k +
           "steady_p95_mm=" + Fixed(s.steady_p95_mm, 3) + "\n" + k +
           "steady_max_mm=" + Fixed(s.steady_max_mm, 3) + "\n" + k +
           "tracking_mean_mm=" + Fixed(s.tracking_mean_mm, 3) + "\n" + k +
           "tracking_max_mm=" + Fixed(s.tracking_max_mm, 3) + "\n" + k +
           "meets_paper_bars=" + (s.meets_paper_bars ? "true" : "false") + "\n" + k +
           "meets_precision_goal=" + (s.meets_precision_goal ? "true" : "false") + "\n";
  }
  md +=
      "\n\"Reached at least once\" counts targets the tip came within the threshold of at any "
      "step; \"held-out success\" needs it to stay there through the final window. Paper's "
      "bars and precision goal are judged over the whole suite (the paper's targets, the "
      "held-out set, the four trajectories): bars = every position task within 5 mm with "
      "steady-state <= 3 mm and every tracking error <= 5 mm; precision goal = every "
      "position task held with steady-state <= 1 mm and every tracking error <= 2 mm.\n\n";
  return md;
}

std::string PaperTasksSection(const std::vector<NamedController>& controllers,
                              const std::vector<eval::EvalReport>& reports,
                              const eval::EvalSettings& es, std::string* kv) {
  std::string md =
      "## The paper's targets (Fig. 2)\n\n| task | controller | success | steps to reach | "
      "steady-state (mm) | final (mm) |\n|---|---|---|---:|---:|---:|\n";
  for (const env::PositionTask& task : env::PaperPositionTasks()) {
    for (size_t c = 0; c < controllers.size(); ++c) {
      const eval::TaskResult* r = FindTask(reports[c], task.name);
      if (r == nullptr) continue;
      char target[96];
      std::snprintf(target, sizeof(target), "%s (%g, %g, %g)", task.name.c_str(), task.target.x(),
                    task.target.y(), task.target.z());
      md += std::string("| ") + target + " | " + controllers[c].name + " | " +
            (r->success ? "yes" : "no") + " | " +
            (r->steps_to_reach > 0 ? std::to_string(r->steps_to_reach) : std::string("never")) +
            " | " + Fixed(r->steady_state_error_mm) + " | " + Fixed(r->final_error_mm) + " |\n";
      *kv += KeyName(controllers[c].name) + "." + task.name +
             "_steady_mm=" + Fixed(r->steady_state_error_mm, 3) + "\n";
    }
  }
  md += "\n## Tracking (Fig. 3)\n\nErrors after the " + std::to_string(es.settle_steps) +
        " settle steps, at " + Fixed(es.tracking_speed_mm_per_step) +
        " mm/step.\n\n| trajectory | controller | mean (mm) | max (mm) |\n|---|---|---:|---:|\n";
  for (const eval::TaskResult& first : reports.front().tasks) {
    if (!first.tracking) continue;
    for (size_t c = 0; c < controllers.size(); ++c) {
      const eval::TaskResult* r = FindTask(reports[c], first.name);
      if (r == nullptr) continue;
      md += "| " + first.name + " | " + controllers[c].name + " | " + Fixed(r->mean_error_mm) +
            " | " + Fixed(r->max_error_mm) + " |\n";
    }
  }
  return md;
}

// The main run's tip against the target, every controller's error.
util::Status WriteTraceFigures(const std::vector<NamedController>& controllers,
                               const std::vector<eval::EvalReport>& reports,
                               const std::string& main_run, const eval::EvalSettings& es,
                               double threshold, const std::filesystem::path& out_dir,
                               std::vector<std::string>* figures) {
  std::vector<LabeledReport> labeled;
  for (size_t c = 0; c < controllers.size(); ++c) {
    labeled.push_back({controllers[c].name, &reports[c]});
  }
  PaperFigureSettings fs;
  fs.position_title = [&](const env::PositionTask& task) {
    char title[160];
    std::snprintf(title, sizeof(title), "Position %s: target (%g, %g, %g) mm, %s policy",
                  task.name.c_str(), task.target.x(), task.target.y(), task.target.z(),
                  main_run.c_str());
    return std::string(title);
  };
  fs.tracking_title = [&](const std::string& name) {
    return "Tracking " + name + ", " + main_run + " policy";
  };
  fs.position_threshold_mm = fs.tracking_threshold_mm = threshold;
  fs.settle_steps = es.settle_steps;
  for (const env::Trajectory& t : env::PaperTrajectories()) fs.tracking_tasks.push_back(t.name());
  return WritePaperFigures(out_dir, labeled, fs, figures);
}

}  // namespace

util::Status WriteComparison(const std::vector<ComparedRun>& runs,
                             const ComparisonSettings& settings,
                             const std::filesystem::path& out_dir, ComparisonOutput* output) {
  const env::EnvSettings& env = runs.front().env;
  const eval::EvalSettings& es = settings.eval;
  const Progress& progress = settings.progress;
  const std::vector<NamedController> controllers = Controllers(runs, progress);

  if (progress) progress("evaluating " + std::to_string(controllers.size()) + " controllers");
  std::vector<eval::EvalReport> reports;
  for (const NamedController& c : controllers) {
    reports.push_back(eval::Evaluate(c.env, es, c.controller));
  }
  std::string& kv = output->key_values;
  std::vector<std::string>& figures = output->figures;
  std::string md = "# Reproduction results\n\nGenerated by `" + settings.command + "`.\n\n";
  md += "Arm: " + ArmText(env.arm) + ". " + ProtocolText(es, env) + "\n";
  md += RunsSection(runs, &kv);
  md += HeldOutSection(controllers, reports, &kv);
  md += PaperTasksSection(controllers, reports, es, &kv);
  if (progress) progress("whole-workspace suite");
  md += '\n';
  md += WorkspaceSection(controllers, env, WorkspaceSuiteSettings(), &kv);

  SOFTARM_RETURN_IF_ERROR(WriteTraceFigures(controllers, reports, runs.front().name, es,
                                            env.reward.success_threshold_mm, out_dir, &figures));
  std::vector<NamedHistory> histories;
  for (const ComparedRun& r : runs) histories.push_back({r.name, &r.history});
  SOFTARM_RETURN_IF_ERROR(
      plot::WriteSvg((out_dir / "training_curves.svg").string(), TrainingCurvesFigure(histories)));
  figures.push_back("training_curves.svg");

  if (progress) progress("speed sweep");
  const std::vector<SweepRow> sweep = SpeedSweep(env, controllers, settings.speeds);
  SOFTARM_RETURN_IF_ERROR(
      plot::WriteSvg((out_dir / "speed_sweep.svg").string(),
                     SpeedSweepFigure(controllers, sweep, env.max_increment_mm)));
  figures.push_back("speed_sweep.svg");
  md += "\n" + SpeedSweepSection(controllers, sweep, env.max_increment_mm, &kv);

  if (settings.robustness) {
    if (progress) progress("robustness of " + runs.front().name);
    const NamedController& main = controllers.front();
    const std::vector<RobustnessRow> rows =
        RobustnessStudy(main.env, main.controller, es, StandardRobustnessVariants(), progress);
    md += "\n" + RobustnessSection(main.env, rows, es, &kv);
  }
  md += "\n## Figures\n\n";
  for (const std::string& f : figures) md += "- [" + f + "](" + f + ")\n";
  return WriteText(out_dir / "results.md", md);
}

}  // namespace softarm::report
