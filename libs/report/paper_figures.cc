#include "libs/report/paper_figures.h"

#include <algorithm>

#include "libs/plot/svg_chart.h"
#include "libs/report/tables.h"

namespace softarm::report {

util::Status WriteTraceFigure(const std::filesystem::path& path, const std::string& title,
                              std::vector<plot::LabeledResult> runs, double threshold_mm,
                              int settle_steps, std::vector<std::string>* written) {
  std::erase_if(runs, [](const plot::LabeledResult& r) { return r.result == nullptr; });
  if (runs.empty()) return util::OkStatus();
  plot::TraceFigureSettings fs;
  fs.title = title;
  fs.threshold_mm = threshold_mm;
  fs.settle_steps = settle_steps;
  SOFTARM_RETURN_IF_ERROR(plot::WriteSvg(path.string(), plot::TraceFigure(runs, fs)));
  if (written != nullptr) written->push_back(path.filename().string());
  return util::OkStatus();
}

util::Status WritePaperFigures(const std::filesystem::path& dir,
                               const std::vector<LabeledReport>& runs,
                               const PaperFigureSettings& settings,
                               std::vector<std::string>* written) {
  if (runs.empty()) return util::OkStatus();
  auto labeled = [&](const std::string& task) {
    std::vector<plot::LabeledResult> out;
    for (const LabeledReport& r : runs) out.push_back({r.label, FindTask(*r.report, task)});
    return out;
  };
  for (const env::PositionTask& task : env::PaperPositionTasks()) {
    SOFTARM_RETURN_IF_ERROR(WriteTraceFigure(dir / ("position_" + task.name + ".svg"),
                                             settings.position_title(task), labeled(task.name),
                                             settings.position_threshold_mm, 0, written));
  }
  std::vector<std::string> tracking = settings.tracking_tasks;
  if (tracking.empty()) {
    for (const eval::TaskResult& r : runs.front().report->tasks) {
      if (r.tracking) tracking.push_back(r.name);
    }
  }
  for (const std::string& name : tracking) {
    SOFTARM_RETURN_IF_ERROR(WriteTraceFigure(
        dir / ("tracking_" + name + ".svg"), settings.tracking_title(name), labeled(name),
        settings.tracking_threshold_mm, settings.settle_steps, written));
  }
  return util::OkStatus();
}

eval::EvalReport RunPaperTasks(const env::EnvSettings& env, const eval::EvalSettings& es,
                               const eval::Controller& controller) {
  eval::EvalReport report;
  for (const env::PositionTask& task : env::PaperPositionTasks()) {
    report.tasks.push_back(
        eval::RunPosition(env, task, es.position_steps, es.steady_state_window, controller));
  }
  for (const env::Trajectory& t :
       env::PaperTrajectories(es.tracking_speed_mm_per_step, es.settle_steps)) {
    report.tasks.push_back(eval::RunTrajectory(env, t, controller));
  }
  return report;
}

util::Status WriteEndOfRunFigures(const env::EnvSettings& env, const eval::Controller& policy,
                                  const std::filesystem::path& dir) {
  const eval::EvalSettings es;
  const eval::EvalReport report = RunPaperTasks(env, es, policy);
  PaperFigureSettings fs;
  fs.position_title = [](const env::PositionTask& t) {
    return "Position " + t.name + " (best policy)";
  };
  fs.tracking_title = [](const std::string& name) { return "Tracking " + name + " (best policy)"; };
  fs.position_threshold_mm = env.reward.success_threshold_mm;
  // The tracking figures keep the plot's default threshold line, as they always have.
  fs.settle_steps = es.settle_steps;
  return WritePaperFigures(dir, {{"policy", &report}}, fs, nullptr);
}

}  // namespace softarm::report
