// Trace figures: panel layout and series of the Fig. 2/3-style plots.
#include "libs/plot/eval_figures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tests/plot/svg_text_bounds.h"

namespace softarm::plot {
namespace {

eval::TaskResult SyntheticRun(int steps, double start_error, double tracking_error) {
  eval::TaskResult r;
  r.name = "synthetic";
  for (int s = 0; s < steps; ++s) {
    eval::StepTrace t;
    t.lengths = arm::Lengths::Constant(160);
    t.target = Eigen::Vector3d(100 + s, 50, 300);
    const double e = s < 10 ? start_error : tracking_error;
    t.tip = t.target + Eigen::Vector3d(e, 0, 0);
    t.error_mm = e;
    r.trace.push_back(t);
  }
  return r;
}

TEST(EvalFiguresTest, PositionFigureHasAxisPanelsAndAnErrorPanelForEveryRun) {
  const eval::TaskResult policy = SyntheticRun(30, 50, 1);
  const eval::TaskResult baseline = SyntheticRun(30, 40, 0.5);
  TraceFigureSettings fs;
  fs.title = "paper_a & co";
  const Figure f = TraceFigure({{"policy", &policy}, {"IK baseline", &baseline}}, fs);
  ASSERT_EQ(f.panels.size(), 4u);
  EXPECT_EQ(f.title, "paper_a & co");
  for (int axis = 0; axis < 3; ++axis) {
    ASSERT_EQ(f.panels[axis].series.size(), 2u);
    EXPECT_EQ(f.panels[axis].series[0].x.size(), 30u);
    EXPECT_EQ(f.panels[axis].series[0].x.front(), 1);  // steps count from 1
    EXPECT_TRUE(f.panels[axis].series[1].dashed);      // the target
  }
  EXPECT_EQ(f.panels[0].series[1].y[5], 105);
  const Panel& error = f.panels[3];
  ASSERT_EQ(error.series.size(), 3u);  // two runs and the threshold
  EXPECT_EQ(error.series[0].name, "error (policy)");
  EXPECT_EQ(error.series[1].name, "error (IK baseline)");
  EXPECT_EQ(error.series[2].name, "threshold");
  EXPECT_TRUE(std::isnan(error.y_max));  // position tasks: full range
  const std::string svg = RenderSvg(f);
  EXPECT_NE(svg.find("paper_a &amp; co"), std::string::npos);
}

TEST(EvalFiguresTest, TrackingErrorPanelShowsTheRangeAfterSettling) {
  const eval::TaskResult run = SyntheticRun(100, 80, 2);
  TraceFigureSettings fs;
  fs.settle_steps = 10;
  fs.threshold_mm = 5;
  const Figure f = TraceFigure({{"policy", &run}}, fs);
  const Panel& error = f.panels.back();
  EXPECT_EQ(error.y_min, 0);
  EXPECT_DOUBLE_EQ(error.y_max, 7.5);  // max(1.1 * 2, 1.5 * threshold)
  EXPECT_EQ(error.series.back().name, "end of settle");
  EXPECT_EQ(RenderSvg(f).find("nan"), std::string::npos);
}

TEST(EvalFiguresTest, NoRunsGiveEmptyPanels) {
  const Figure f = TraceFigure({}, TraceFigureSettings{});
  EXPECT_EQ(f.panels.size(), 4u);
  EXPECT_NE(RenderSvg(f).find("</svg>"), std::string::npos);
}

// `softarm play --plot` and `plot-eval` figures keep every label inside the canvas,
// whatever the controllers are called; the tracking title is the longest one there is.
TEST(EvalFiguresTest, TraceFiguresKeepTheirTextInside) {
  const eval::TaskResult policy = SyntheticRun(120, 60, 3);
  const eval::TaskResult baseline = SyntheticRun(120, 40, 2);
  for (const std::string& label :
       {std::string("policy"), std::string("IK baseline"),
        std::string("run_20261215_134500_ddpg_seed_7 (best policy v123456)")}) {
    TraceFigureSettings fs;
    fs.title = "Tracking paper_line_1, " + label + " policy";
    fs.settle_steps = 20;
    const Figure f = TraceFigure({{label, &policy}, {"IK baseline", &baseline}}, fs);
    EXPECT_EQ(testing::TextOutsideViewBox(RenderSvg(f)), "") << label;
    fs.settle_steps = 0;
    EXPECT_EQ(testing::TextOutsideViewBox(RenderSvg(TraceFigure({{label, &policy}}, fs))), "")
        << label;
  }
}

}  // namespace
}  // namespace softarm::plot
