#include "libs/plot/eval_figures.h"

#include <algorithm>

namespace softarm::plot {
namespace {

// Error series use their own colours so that they never read as one of the axes.
constexpr const char* kErrorColors[] = {"#d62728", "#7f7f7f", "#9467bd", "#8c564b"};
constexpr const char* kAxisColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c"};
constexpr const char* kAxisNames[] = {"x", "y", "z"};

std::vector<double> Steps(const eval::TaskResult& r) {
  std::vector<double> x(r.trace.size());
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i + 1);
  return x;
}

}  // namespace

Figure TraceFigure(const std::vector<LabeledResult>& runs, const TraceFigureSettings& settings) {
  Figure figure;
  figure.title = settings.title;
  figure.panel_height = 230;
  const eval::TaskResult* main = runs.empty() ? nullptr : runs.front().result;
  const std::string main_label = runs.empty() ? "" : runs.front().label;
  for (int axis = 0; axis < 3; ++axis) {
    Panel panel;
    panel.title = std::string("Tip ") + kAxisNames[axis] + " vs target";
    panel.x_label = "step";
    panel.y_label = std::string(kAxisNames[axis]) + " (mm)";
    Series tip, target;
    tip.name = "tip " + std::string(kAxisNames[axis]) + " (" + main_label + ")";
    tip.color = kAxisColors[axis];
    target.name = "target " + std::string(kAxisNames[axis]);
    target.color = "#000000";
    target.dashed = true;
    target.width = 1.2;
    if (main != nullptr) {
      tip.x = Steps(*main);
      target.x = tip.x;
      for (const eval::StepTrace& s : main->trace) {
        tip.y.push_back(s.tip[axis]);
        target.y.push_back(s.target[axis]);
      }
    }
    // The target is drawn last so that its dashes stay visible on a tip that follows it.
    panel.series = {std::move(tip), std::move(target)};
    figure.panels.push_back(std::move(panel));
  }
  Panel error;
  error.title = "Tip error";
  error.x_label = "step";
  error.y_label = "error (mm)";
  error.y_include_zero = true;
  size_t longest = 0;
  double worst = 0, worst_after_settle = 0;
  for (size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].result == nullptr) continue;
    const eval::TaskResult& r = *runs[i].result;
    Series s;
    s.name = "error (" + runs[i].label + ")";
    s.color = kErrorColors[i % (sizeof(kErrorColors) / sizeof(kErrorColors[0]))];
    s.dashed = i > 0;
    s.x = Steps(r);
    for (const eval::StepTrace& t : r.trace) {
      s.y.push_back(t.error_mm);
      worst = std::max(worst, t.error_mm);
      if (static_cast<int>(s.y.size()) > settings.settle_steps) {
        worst_after_settle = std::max(worst_after_settle, t.error_mm);
      }
    }
    longest = std::max(longest, r.trace.size());
    error.series.push_back(std::move(s));
  }
  if (settings.threshold_mm > 0 && longest > 0) {
    Series threshold;
    threshold.name = "threshold";
    threshold.color = "#2ca02c";
    threshold.dashed = true;
    threshold.width = 1.0;
    threshold.x = {1.0, static_cast<double>(longest)};
    threshold.y = {settings.threshold_mm, settings.threshold_mm};
    error.series.push_back(std::move(threshold));
  }
  if (settings.settle_steps > 0 && longest > 0) {
    Series settle;
    settle.name = "end of settle";
    settle.color = "#bbbbbb";
    settle.dashed = true;
    settle.width = 1.0;
    settle.x = {static_cast<double>(settings.settle_steps),
                static_cast<double>(settings.settle_steps)};
    settle.y = {0.0, std::max(worst, settings.threshold_mm)};
    error.series.push_back(std::move(settle));
  }
  if (settings.settle_steps > 0 && worst > 0) {
    // Tracking: the approach from the straight start pose dwarfs the tracking error, so
    // the panel shows the range after the settle period (and the threshold).
    error.y_min = 0;
    error.y_max = std::max(worst_after_settle * 1.1, settings.threshold_mm * 1.5);
    if (error.y_max < worst) error.title = "Tip error (approach clipped; tracking range shown)";
  }
  figure.panels.push_back(std::move(error));
  return figure;
}

}  // namespace softarm::plot
