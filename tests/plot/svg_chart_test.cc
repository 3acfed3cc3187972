// The SVG chart writer: structure of the document, ticks, escaping and robustness to
// empty, constant and non-finite data.
#include "libs/plot/svg_chart.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "tests/plot/svg_text_bounds.h"

namespace softarm::plot {
namespace {

size_t Count(const std::string& haystack, const std::string& needle) {
  size_t n = 0;
  for (size_t pos = haystack.find(needle); pos != std::string::npos;
       pos = haystack.find(needle, pos + needle.size())) {
    ++n;
  }
  return n;
}

Series Ramp(std::string name, int n, double slope, bool dashed = false) {
  Series s;
  s.name = std::move(name);
  s.dashed = dashed;
  for (int i = 0; i < n; ++i) {
    s.x.push_back(i);
    s.y.push_back(slope * i);
  }
  return s;
}

// No "nan"/"inf" anywhere (case-insensitive), which is what a viewer would choke on.
void ExpectAllFinite(const std::string& svg) {
  std::string lower = svg;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  EXPECT_EQ(lower.find("nan"), std::string::npos);
  EXPECT_EQ(lower.find("inf"), std::string::npos);
}

TEST(SvgChartTest, FigureHasPanelsTitlesSeriesAndLegend) {
  Figure f;
  f.title = "Tip vs target";
  Panel position;
  position.title = "Position";
  position.x_label = "step";
  position.y_label = "mm";
  position.series.push_back(Ramp("tip x", 50, 1.0));
  position.series.push_back(Ramp("target x", 50, 1.1, /*dashed=*/true));
  Panel error;
  error.title = "Error";
  error.series.push_back(Ramp("error", 50, -0.5));
  f.panels = {position, error};
  const std::string svg = RenderSvg(f);

  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  EXPECT_NE(svg.find("</svg>\n"), std::string::npos);
  EXPECT_EQ(Count(svg, "<polyline class=\"series\""), 3u);
  EXPECT_EQ(Count(svg, "stroke-dasharray"), 2u);  // the dashed line and its legend sample
  EXPECT_EQ(Count(svg, "<g class=\"panel\">"), 2u);
  EXPECT_NE(svg.find(">Tip vs target</text>"), std::string::npos);
  EXPECT_NE(svg.find(">Position</text>"), std::string::npos);
  EXPECT_NE(svg.find(">Error</text>"), std::string::npos);
  EXPECT_NE(svg.find(">step</text>"), std::string::npos);
  EXPECT_NE(svg.find(">mm</text>"), std::string::npos);
  EXPECT_NE(svg.find(">tip x</text>"), std::string::npos);
  EXPECT_NE(svg.find(">target x</text>"), std::string::npos);
  EXPECT_NE(svg.find(">error</text>"), std::string::npos);
  // Palette colours differ between the first two series.
  EXPECT_NE(svg.find("#1f77b4"), std::string::npos);
  EXPECT_NE(svg.find("#ff7f0e"), std::string::npos);
  // Each polyline holds all 50 points.
  const size_t start = svg.find("points=\"");
  const size_t end = svg.find('"', start + 8);
  EXPECT_EQ(Count(svg.substr(start, end - start), ","), 50u);
  ExpectAllFinite(svg);
}

TEST(SvgChartTest, EscapesXmlSpecialCharactersInAllText) {
  EXPECT_EQ(EscapeXml("a<b & c>\"d\" 'e'"), "a&lt;b &amp; c&gt;&quot;d&quot; &apos;e&apos;");
  Figure f;
  f.title = "<script>&";
  Panel p;
  p.title = "x < y";
  p.x_label = "t & u";
  p.y_label = "\"mm\"";
  Series s = Ramp("tip <1>", 3, 1);
  s.color = "red\" onload=\"x";
  p.series.push_back(s);
  f.panels.push_back(p);
  const std::string svg = RenderSvg(f);
  EXPECT_EQ(svg.find("<script>"), std::string::npos);
  EXPECT_NE(svg.find("&lt;script&gt;&amp;"), std::string::npos);
  EXPECT_NE(svg.find(">x &lt; y</text>"), std::string::npos);
  EXPECT_NE(svg.find(">t &amp; u</text>"), std::string::npos);
  EXPECT_NE(svg.find(">&quot;mm&quot;</text>"), std::string::npos);
  EXPECT_NE(svg.find(">tip &lt;1&gt;</text>"), std::string::npos);
  EXPECT_EQ(svg.find("onload=\"x"), std::string::npos);
}

TEST(SvgChartTest, NonFiniteValuesAreSkippedAndBreakTheLine) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Series s;
  s.name = "gappy";
  s.x = {0, 1, 2, 3, 4, 5, 6, 7};
  s.y = {1, 2, nan, 3, 4, inf, 5, -inf};
  Panel p;
  p.series.push_back(s);
  Figure f;
  f.panels.push_back(p);
  const std::string svg = RenderSvg(f);
  // Runs: {0,1}, {3,4} as polylines; {6} alone as a dot.
  EXPECT_EQ(Count(svg, "<polyline class=\"series\""), 2u);
  EXPECT_EQ(Count(svg, "<circle class=\"series\""), 1u);
  ExpectAllFinite(svg);
}

TEST(SvgChartTest, EmptyAndConstantSeriesStillRender) {
  Figure f;
  Panel empty;
  empty.title = "nothing";
  empty.series.push_back(Series{.name = "none"});
  Panel constant;
  Series c;
  c.name = "flat";
  c.x = {0, 1, 2};
  c.y = {7, 7, 7};
  constant.series.push_back(c);
  Panel all_nan;
  Series n;
  n.x = {0, 1};
  n.y = {std::nan(""), std::nan("")};
  all_nan.series.push_back(n);
  Panel no_series;
  f.panels = {empty, constant, all_nan, no_series};
  const std::string svg = RenderSvg(f);
  EXPECT_EQ(Count(svg, "<g class=\"panel\">"), 4u);
  EXPECT_EQ(Count(svg, "<polyline class=\"series\""), 1u);  // only the constant one
  EXPECT_NE(svg.find(">none</text>"), std::string::npos);   // legend kept
  ExpectAllFinite(svg);
  // A figure without panels is still a valid document.
  const std::string bare = RenderSvg(Figure{});
  EXPECT_NE(bare.find("</svg>"), std::string::npos);
}

TEST(SvgChartTest, ExtremeValuesStayFinite) {
  Series s;
  s.x = {0, 1, 2};
  s.y = {-std::numeric_limits<double>::max(), 0, std::numeric_limits<double>::max()};
  Panel p;
  p.series.push_back(s);
  Figure f;
  f.panels.push_back(p);
  ExpectAllFinite(RenderSvg(f));
}

TEST(SvgChartTest, FixedYLimitsOverrideTheDataRange) {
  Panel p;
  p.series.push_back(Ramp("big", 10, 100));  // 0 .. 900
  p.y_min = 0;
  p.y_max = 10;
  Figure f;
  f.panels.push_back(p);
  const std::string svg = RenderSvg(f);
  EXPECT_NE(svg.find(">10</text>"), std::string::npos);
  EXPECT_EQ(svg.find(">900</text>"), std::string::npos);
  EXPECT_NE(svg.find("clip-path=\"url(#plot-area-0)\""), std::string::npos);
  ExpectAllFinite(svg);
}

TEST(SvgChartTest, NiceAxisUsesRoundStepsCoveringTheData) {
  const Axis a = NiceAxis(0.3, 9.7);
  EXPECT_DOUBLE_EQ(a.step, 2);
  EXPECT_DOUBLE_EQ(a.min, 0);
  EXPECT_DOUBLE_EQ(a.max, 10);
  ASSERT_EQ(a.ticks.size(), 6u);
  EXPECT_DOUBLE_EQ(a.ticks.back(), 10);

  const Axis b = NiceAxis(-91.2, 311.5);
  EXPECT_DOUBLE_EQ(b.step, 100);
  EXPECT_LE(b.min, -91.2);
  EXPECT_GE(b.max, 311.5);

  const Axis constant = NiceAxis(5, 5);
  EXPECT_LT(constant.min, 5);
  EXPECT_GT(constant.max, 5);

  const Axis zero = NiceAxis(0, 0);
  EXPECT_LT(zero.min, 0);
  EXPECT_GT(zero.max, 0);

  const Axis bad = NiceAxis(std::nan(""), 1);
  EXPECT_DOUBLE_EQ(bad.min, 0);
  EXPECT_DOUBLE_EQ(bad.max, 1);

  const Axis tiny = NiceAxis(0.001, 0.0042);
  EXPECT_NEAR(tiny.step, 0.001, 1e-15);
  EXPECT_EQ(FormatTick(tiny.ticks[1], tiny.step), "0.002");
}

TEST(SvgChartTest, FormatTickNeverPrintsNegativeZero) {
  EXPECT_EQ(FormatTick(-0.0, 1), "0");
  EXPECT_EQ(FormatTick(-1e-17, 0.5), "0.0");
  EXPECT_EQ(FormatTick(150, 50), "150");
  EXPECT_EQ(FormatTick(2.5, 0.5), "2.5");
}

TEST(SvgChartTest, WriteSvgWritesTheFileAndReportsErrors) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("plot_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  Figure f;
  Panel p;
  p.series.push_back(Ramp("a", 10, 1));
  f.panels.push_back(p);
  std::string error;
  const std::string path = (dir / "chart.svg").string();
  ASSERT_TRUE(WriteSvg(path, f, &error)) << error;
  std::ifstream in(path);
  std::stringstream contents;
  contents << in.rdbuf();
  EXPECT_EQ(contents.str(), RenderSvg(f));
  std::ifstream csv_in(dir / "chart.csv");
  std::stringstream csv;
  csv << csv_in.rdbuf();
  EXPECT_EQ(csv.str(), RenderCsv(f));
  EXPECT_FALSE(WriteSvg((dir / "missing" / "chart.svg").string(), f, &error));
  EXPECT_FALSE(error.empty());
  std::filesystem::remove_all(dir);
}

TEST(SvgChartTest, CsvHoldsEveryPointInLongFormWithQuotingAndGaps) {
  Figure f;
  Panel p;
  p.title = "tip, \"x\"";
  p.x_label = "step";
  p.y_label = "mm";
  Series s;
  s.name = "policy";
  s.x = {0, 1, 2};
  s.y = {1.5, std::numeric_limits<double>::quiet_NaN(), 1e-12};
  p.series.push_back(s);
  p.series.push_back(Ramp("target", 2, 2.0));
  f.panels.push_back(p);
  EXPECT_EQ(RenderCsv(f),
            "panel,series,x_label,y_label,x,y\n"
            "\"tip, \"\"x\"\"\",policy,step,mm,0,1.5\n"
            "\"tip, \"\"x\"\"\",policy,step,mm,1,\n"
            "\"tip, \"\"x\"\"\",policy,step,mm,2,1e-12\n"
            "\"tip, \"\"x\"\"\",target,step,mm,0,0\n"
            "\"tip, \"\"x\"\"\",target,step,mm,1,2\n");
}

TEST(SvgChartTest, CsvPathReplacesTheExtension) {
  EXPECT_EQ(CsvPathFor("/a/b/training.svg"), "/a/b/training.csv");
  EXPECT_EQ(CsvPathFor("plot"), "plot.csv");
}

}  // namespace
}  // namespace softarm::plot

namespace softarm::plot {
namespace {

// Text is never cut at the canvas edge, however long the labels get; where it fits the
// defaults, the layout is the old one.
class SvgTextFitsTest : public ::testing::Test {
 protected:
  static void ExpectInside(const Figure& f) {
    const std::string svg = RenderSvg(f);
    EXPECT_EQ(testing::TextOutsideViewBox(svg), "") << svg.substr(0, 400);
  }
  static std::string Dimensions(const Figure& f) {
    const std::string svg = RenderSvg(f);
    const size_t at = svg.find("viewBox=\"");
    return svg.substr(at + 9, svg.find('"', at + 9) - at - 9);
  }
};

TEST_F(SvgTextFitsTest, ShortLabelsKeepTheDefaultLayout) {
  Figure f;
  f.title = "Tip vs target";
  Panel p;
  p.title = "Position";
  p.x_label = "step";
  p.y_label = "mm";
  p.series = {Ramp("tip x", 20, 1.0), Ramp("target x", 20, 1.0, true)};
  f.panels = {p};
  EXPECT_EQ(Dimensions(f), "0 0 900 332");
  const std::string svg = RenderSvg(f);
  EXPECT_NE(svg.find("<rect x=\"72\" y=\"62\" width=\"658\" height=\"224\""), std::string::npos);
  EXPECT_NE(svg.find("<text class=\"legend\" x=\"772\" y=\"76\" font-size=\"11\">tip x</text>"),
            std::string::npos);
  ExpectInside(f);
}

TEST_F(SvgTextFitsTest, AWideLegendWidensTheCanvasNotThePlot) {
  Figure f;
  Panel p;
  p.series = {Ramp("steady-state mean (mm)", 20, 1.0), Ramp("tracking mean (mm)", 20, 2.0)};
  f.panels = {p};
  const std::string svg = RenderSvg(f);
  // The plot area is as wide as before; the canvas grows by what the label needs.
  EXPECT_NE(svg.find("<rect x=\"72\" y=\"30\" width=\"658\" height=\"224\""), std::string::npos);
  EXPECT_EQ(Dimensions(f), "0 0 915.08 300");
  ExpectInside(f);
}

TEST_F(SvgTextFitsTest, ALongLegendMovesBelowThePlot) {
  Figure f;
  f.title = "Training";
  Panel a, b;
  a.x_label = "step";
  a.series = {Ramp("error (run_20261215_134500 trained with a long name, seed 7)", 20, 1.0),
              Ramp("threshold", 20, 0.0, true), Ramp("end of settle", 20, 2.0, true)};
  b.series = {Ramp("score", 20, 1.0)};
  f.panels = {a, b};
  const std::string svg = RenderSvg(f);
  EXPECT_EQ(Dimensions(f), "0 0 900 676");  // one legend row (18 px + 4) under each panel
  // Every panel's plot spans the same width, now nearly the whole canvas.
  EXPECT_EQ(Count(svg, "width=\"804\" height=\"224\" fill=\"none\""), 2u) << svg;
  ExpectInside(f);
}

TEST_F(SvgTextFitsTest, ManyEntriesMoveBelowTooAndNothingIsCut) {
  Figure f;
  f.panel_height = 150;
  Panel p;
  for (int i = 0; i < 12; ++i) p.series.push_back(Ramp("run " + std::to_string(i), 10, i));
  f.panels = {p};
  ExpectInside(f);
  EXPECT_NE(RenderSvg(f).find("width=\"804\" height=\"74\" fill=\"none\""), std::string::npos);
}

TEST_F(SvgTextFitsTest, LongTitlesLabelsAndTicksFit) {
  Figure f;
  f.title = std::string(150, 'W');
  f.width = 200;
  Panel p;
  p.title = "A panel title much longer than the plot area of a narrow figure would allow";
  p.x_label = "an x label that is also much longer than a narrow figure is wide, by far";
  p.y_label = "a y label longer than the panel is tall, rotated along the y axis of it";
  Series s = Ramp("s", 10, -123456.7);
  p.series = {s};
  f.panels = {p};
  ExpectInside(f);
  // The wide negative y ticks widen the left margin.
  EXPECT_EQ(RenderSvg(f).find("<rect x=\"72\" y=\""), std::string::npos);
}

TEST_F(SvgTextFitsTest, EscapedAndNonAsciiTextIsMeasured) {
  Figure f;
  Panel p;
  p.series = {Ramp("a<b & \"c\" \xc2\xb1 0.5 \xc2\xb5m, \xe2\x80\x94 long enough to widen", 5, 1)};
  f.panels = {p};
  ExpectInside(f);
}

TEST(SvgChartTest, LogAxisCoversTheDecadesOfTheData) {
  const Axis a = LogAxis(0.05, 27);
  EXPECT_DOUBLE_EQ(a.min, 0.01);
  EXPECT_DOUBLE_EQ(a.max, 100);
  // Four decades: the decades only.
  ASSERT_EQ(a.ticks.size(), 5u);
  EXPECT_DOUBLE_EQ(a.ticks[1], 0.1);
  const Axis short_range = LogAxis(0.3, 4);
  EXPECT_DOUBLE_EQ(short_range.min, 0.1);
  EXPECT_DOUBLE_EQ(short_range.max, 10);
  // 0.1 0.2 0.5 1 2 5 10.
  EXPECT_EQ(short_range.ticks.size(), 7u);
  const Axis bad = LogAxis(-1, 0);
  EXPECT_DOUBLE_EQ(bad.min, 0.1);
  EXPECT_DOUBLE_EQ(bad.max, 10);
}

TEST(SvgChartTest, LogPanelSeparatesTheLastMillimetre) {
  Series s;
  s.name = "error";
  s.x = {0, 1, 2, 3};
  s.y = {20, 1, 0.05, 0};  // the 0 is drawn at the bottom, not dropped
  Panel p;
  p.series.push_back(s);
  p.y_log = true;
  p.y_include_zero = true;  // ignored on a log axis
  Figure f;
  f.panels.push_back(p);
  const std::string svg = RenderSvg(f);
  EXPECT_NE(svg.find(">0.01</text>"), std::string::npos);
  EXPECT_NE(svg.find(">100</text>"), std::string::npos);
  EXPECT_EQ(svg.find("text-anchor=\"end\" font-size=\"11\">0</text>"), std::string::npos)
      << "no y tick at 0 on a log axis";
  ExpectAllFinite(svg);
  // 1 mm and 0.05 mm are more than a fifth of the plot height apart (on the old linear
  // 0-30 mm axis they were 1/30 apart).
  const std::size_t at = svg.find("points=\"");
  ASSERT_NE(at, std::string::npos);
  std::istringstream points(svg.substr(at + 8, svg.find('"', at + 8) - at - 8));
  std::vector<double> ys;
  std::string pair;
  while (points >> pair) ys.push_back(std::stod(pair.substr(pair.find(',') + 1)));
  ASSERT_EQ(ys.size(), 4u);
  EXPECT_GT(ys[2] - ys[1], 40);
  EXPECT_GE(ys[3], ys[2]);
}

}  // namespace
}  // namespace softarm::plot
