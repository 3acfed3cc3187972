// The paper-style trace figures (Fig. 2 position, Fig. 3 tracking; plot::TraceFigure) of
// one or more controllers' evaluations, as `softarm report`, `softarm plot-eval` and the
// end of `softarm train` write them.
//
// Contract: the Run* functions are deterministic and single-threaded (they run the
// controller); the Write* functions replace their SVG files and fail with the IoError of
// the first file they cannot write (the figures before it stay written).
#ifndef SOFTARM_LIBS_REPORT_PAPER_FIGURES_H_
#define SOFTARM_LIBS_REPORT_PAPER_FIGURES_H_

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "libs/env/env_settings.h"
#include "libs/env/tasks.h"
#include "libs/eval/evaluation.h"
#include "libs/plot/eval_figures.h"
#include "libs/util/result.h"

namespace softarm::report {

// The figure of one task; null results are left out and nothing is written when none is
// left. Appends the file name to `written` (may be null) when it writes.
util::Status WriteTraceFigure(const std::filesystem::path& path, const std::string& title,
                              std::vector<plot::LabeledResult> runs, double threshold_mm,
                              int settle_steps, std::vector<std::string>* written);

// One controller's evaluation as it appears in the legends.
struct LabeledReport {
  std::string label;
  const eval::EvalReport* report = nullptr;  // must outlive the call
};

struct PaperFigureSettings {
  std::function<std::string(const env::PositionTask&)> position_title;
  std::function<std::string(const std::string& trajectory)> tracking_title;
  double position_threshold_mm = plot::TraceFigureSettings().threshold_mm;
  double tracking_threshold_mm = plot::TraceFigureSettings().threshold_mm;
  int settle_steps = env::kDefaultSettleSteps;
  // Tracking figures to draw, in order; empty: every tracking task of runs[0].
  std::vector<std::string> tracking_tasks;
};

// position_<task>.svg for each of env::PaperPositionTasks() and tracking_<name>.svg for
// the tracking tasks, into `dir`. runs[0] is drawn in full, the others as errors only.
util::Status WritePaperFigures(const std::filesystem::path& dir,
                               const std::vector<LabeledReport>& runs,
                               const PaperFigureSettings& settings,
                               std::vector<std::string>* written);

// The paper's two targets and two lines only, each run on its own with traces (no
// held-out set, no curves): what `softarm train` shows of its best policy.
eval::EvalReport RunPaperTasks(const env::EnvSettings& env, const eval::EvalSettings& es,
                               const eval::Controller& controller);

// `softarm train`'s plots/position_*.svg and tracking_*.svg of its best policy.
util::Status WriteEndOfRunFigures(const env::EnvSettings& env, const eval::Controller& policy,
                                  const std::filesystem::path& dir);

}  // namespace softarm::report

#endif  // SOFTARM_LIBS_REPORT_PAPER_FIGURES_H_
