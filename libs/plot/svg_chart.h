// A small, dependency-free SVG line-chart writer for evaluation plots (tip vs target over
// time, error over time): a Figure is one or more Panels stacked vertically, each with a
// title, axis labels, automatic "nice" ticks (1, 2 or 5 times a power of ten), any number
// of named line Series and a legend to the right of the plot area.
//
// Nothing is cut at the canvas edge: titles, labels, ticks and legends are measured with
// libs/plot/text_metrics.h and the layout grows to fit them. Where the text fits the
// defaults (a 72 px left margin, a 170 px legend column) the layout is exactly the
// default one; a wider legend or wider tick labels widen the canvas so that the plot
// area keeps its size, and a legend column wider than 260 px (or too tall for its panel)
// moves below the plot of every panel, in rows, making each panel taller.
//
// Contract: pure functions of their arguments; RenderSvg() never throws for any input
// and always returns a standalone, well-formed SVG document. Non-finite points (NaN,
// +-inf) are skipped and break the line there; empty series draw nothing but keep their
// legend entry; a constant series gets a range around its value; all text is XML-escaped.
// The output never contains "nan" or "inf": every emitted number is finite. WriteSvg()
// replaces the file atomically (util::WriteFileAtomically) and writes the figure's data
// beside it as CSV (same name, .csv), so users can re-plot in their own tools.
#ifndef SOFTARM_LIBS_PLOT_SVG_CHART_H_
#define SOFTARM_LIBS_PLOT_SVG_CHART_H_

#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace softarm::plot {

struct Series {
  // Legend label; an empty name leaves the series out of the legend.
  std::string name;
  // Point coordinates; the shorter of the two vectors sets the number of points.
  std::vector<double> x;
  std::vector<double> y;
  // Any SVG colour ("#1f77b4", "red"); empty picks the next colour of the palette.
  std::string color;
  // Dashed stroke, for references such as the target next to the measured tip.
  bool dashed = false;
  // Stroke width in pixels.
  double width = 1.5;
};

struct Panel {
  // Shown above the plot area.
  std::string title;
  // Axis labels, shown under the x axis and rotated beside the y axis.
  std::string x_label;
  std::string y_label;
  std::vector<Series> series;
  // Extends the y range to include 0 (error plots read better from zero).
  bool y_include_zero = false;
  // Fixed y limits instead of the data's range (NaN: automatic). Lines beyond them are
  // clipped at the plot area; lets a tracking error panel ignore the initial approach.
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
  // Logarithmic y axis (decades, with 2 and 5 between them over a short range), so that
  // errors from 0.01 to 30 mm all read; y_include_zero is ignored, and values <= 0 are
  // drawn at the axis' bottom.
  bool y_log = false;
};

struct Figure {
  // Shown above the first panel; empty for none.
  std::string title;
  // Total width in pixels (the plot area is what the margins and the legend leave);
  // the canvas is wider where its text needs it.
  int width = 900;
  // Height of each panel in pixels, including its title and axis labels (plus the rows
  // of a legend below the plot, and more where a y label needs it).
  int panel_height = 300;
  std::vector<Panel> panels;
};

// An axis: its limits (tick-aligned) and the tick positions inside them.
struct Axis {
  double min = 0;
  double max = 1;
  double step = 0.5;
  std::vector<double> ticks;
};

// Nice ticks covering [lo, hi] with about `target_ticks` intervals. A degenerate range
// (lo == hi) is widened around the value; non-finite or reversed input falls back to
// [0, 1].
Axis NiceAxis(double lo, double hi, int target_ticks = 5);

// Log ticks covering [lo, hi] (both > 0; otherwise [0.1, 10]): the axis runs from the
// decade at or below lo to the decade at or above hi; ticks at each decade, and at 2 and
// 5 times each when it spans at most 3 decades. `step` is 0 (ticks format themselves).
Axis LogAxis(double lo, double hi);

// Formats a tick value with as many decimals as `step` needs, never "-0"; step 0: as
// many as the value needs (log ticks).
std::string FormatTick(double value, double step);

// Escapes &, <, >, " and ' for use in SVG text and attributes.
std::string EscapeXml(std::string_view text);

std::string RenderSvg(const Figure& figure);

// The figure's data in long form, one row per point: header
// `panel,series,x_label,y_label,x,y`, panels and series in drawing order, RFC 4180 quoting
// (fields with a comma, quote or line break are quoted, quotes doubled). A non-finite
// coordinate is an empty field (a gap in the line, read as missing by pandas and R); every
// number is printed with 9 significant digits.
std::string RenderCsv(const Figure& figure);

// The CSV path written next to an SVG: `path` with its extension replaced by .csv
// (appended when it has none).
std::string CsvPathFor(const std::string& svg_path);

// Writes the SVG and its CSV (CsvPathFor), each atomically; false with `error` set when
// either cannot be written (the SVG is written first).
bool WriteSvg(const std::string& path, const Figure& figure, std::string* error);

}  // namespace softarm::plot

#endif  // SOFTARM_LIBS_PLOT_SVG_CHART_H_
