// Figures of evaluation traces in the style of the paper's Fig. 2 (position tasks: tip
// x, y, z against the target over time) and Fig. 3 (tracking: the same plus the error
// over time), built from eval::TaskResult traces. Used by `softarm play --plot` and
// `softarm plot-eval`.
//
// Contract: pure construction of a plot::Figure; results without traces give empty
// panels, never an error. The step axis counts from 1 (the state after the first action),
// matching the rows of `softarm play`.
#ifndef SOFTARM_LIBS_PLOT_EVAL_FIGURES_H_
#define SOFTARM_LIBS_PLOT_EVAL_FIGURES_H_

#include <string>
#include <vector>

#include "libs/eval/evaluation.h"
#include "libs/plot/svg_chart.h"

namespace softarm::plot {

// One controller's run of a task, as it should appear in the legend.
struct LabeledResult {
  // Legend label, e.g. "policy" or "IK baseline".
  std::string label;
  // The run; must outlive the call (its trace is copied into the figure).
  const eval::TaskResult* result = nullptr;
};

struct TraceFigureSettings {
  // Figure title, e.g. "position_paper_1 (policy)".
  std::string title;
  // Draw a dashed reference line at this error (the success threshold), mm; <= 0: none.
  double threshold_mm = 5.0;
  // Tracking tasks: marks the end of the settle period in the error panel and limits
  // that panel to the error range after it (the approach from the start pose would
  // flatten the tracking error); 0: a position task, full range.
  int settle_steps = 0;
};

// Panels: tip x, y and z (solid) against the target (dashed) for runs[0], then the error
// of every run over time. Further runs (e.g. the IK baseline) appear in the error panel
// only, to keep the position panels readable.
Figure TraceFigure(const std::vector<LabeledResult>& runs, const TraceFigureSettings& settings);

}  // namespace softarm::plot

#endif  // SOFTARM_LIBS_PLOT_EVAL_FIGURES_H_
