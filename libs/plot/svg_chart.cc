#include "libs/plot/svg_chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "libs/plot/text_metrics.h"
#include "libs/util/atomic_file.h"

namespace softarm::plot {
namespace {

// The matplotlib "tab10" palette: distinguishable and familiar from the paper's figures.
constexpr const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
constexpr int kPaletteSize = sizeof(kPalette) / sizeof(kPalette[0]);

// Layout in pixels.
constexpr double kFigureTitleHeight = 32;
constexpr double kMarginLeft = 72;    // y tick labels and the rotated y label
constexpr double kLegendWidth = 170;  // legend column right of the plot area (at least)
constexpr double kMarginTop = 30;     // panel title
constexpr double kMarginBottom = 46;  // x tick labels and the x label
constexpr double kLegendRow = 18;
// Legend entries: a 24 px line, 6 px gap, the label; the column starts 12 px right of
// the plot area and keeps 6 px free at the canvas edge.
constexpr double kLegendOffset = 12;
constexpr double kLegendSwatch = 30;
constexpr double kLegendPad = 6;
constexpr double kLegendFont = 11;
// A legend column wider than this (labels of over about 30 characters) moves below
// the plot instead, where entries flow in rows.
constexpr double kMaxLegendWidth = 260;
constexpr double kLegendGap = 18;         // between entries in a row below the plot
constexpr double kRightMarginBelow = 24;  // right of the plot when the legend is below
constexpr double kTickFont = 11;
constexpr double kTextPad = 4;  // kept free between any text and the canvas edge

// Any pixel coordinate is clamped into this band so that wild data cannot produce
// unreadable numbers or overflow; the band lies far outside any sane canvas.
constexpr double kCoordLimit = 1e6;

// Prints a finite number compactly (two decimals suffice for pixels).
std::string Num(double v) {
  if (!std::isfinite(v)) v = 0;
  v = std::clamp(v, -kCoordLimit, kCoordLimit);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", v);
  std::string s(buf);
  // Trim trailing zeros: "12.50" -> "12.5", "12.00" -> "12".
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

struct PanelRanges {
  Range x, y;
};

PanelRanges DataRanges(const Panel& panel) {
  PanelRanges r;
  for (const Series& s : panel.series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      r.x.Add(s.x[i]);
      // A log axis spans the positive values only.
      if (!panel.y_log || s.y[i] > 0) r.y.Add(s.y[i]);
    }
  }
  if (panel.y_include_zero && !panel.y_log && !r.y.empty()) r.y.Add(0.0);
  // Fixed limits replace the data's; an inverted or non-finite pair is ignored (and on a
  // log axis a limit <= 0).
  const bool fixed_lo = std::isfinite(panel.y_min) && (!panel.y_log || panel.y_min > 0);
  const bool fixed_hi = std::isfinite(panel.y_max) && (!panel.y_log || panel.y_max > 0);
  if (fixed_lo || fixed_hi) {
    Range y;
    y.lo = fixed_lo ? panel.y_min : r.y.lo;
    y.hi = fixed_hi ? panel.y_max : r.y.hi;
    if (std::isfinite(y.lo) && std::isfinite(y.hi) && y.lo < y.hi) r.y = y;
  }
  return r;
}

Axis AxisFor(const Range& range) {
  if (range.empty()) return NiceAxis(0, 1);
  return NiceAxis(range.lo, range.hi);
}

// Where everything goes, sized from the text: the defaults (900 px wide, a 170 px legend
// column, a 72 px left margin) stay as they were wherever the text fits them; otherwise
// the canvas grows so that the plot area keeps its size, and a legend too wide for a
// column (or too tall for its panel) moves below the plot of every panel.
struct Layout {
  double width = 0, height = 0;
  double left = kMarginLeft, right = 0;
  bool legend_below = false;
  double title_height = 0;
  double panel_height = 0;  // each panel's, without a legend below
  std::vector<double> panel_top;
  std::vector<double> legend_rows;  // per panel, below the plot
};

double LegendTextWidth(const Series& s) { return TextWidth(s.name, kLegendFont); }

// Rows the legend takes below a plot spanning [left, limit].
int LegendRowsBelow(const Panel& panel, double left, double limit) {
  int rows = 0;
  double x = limit;  // forces a first row
  for (const Series& s : panel.series) {
    if (s.name.empty()) continue;
    const double w = kLegendSwatch + LegendTextWidth(s);
    if (x > left && x + w > limit) {
      ++rows;
      x = left;
    }
    x += w + kLegendGap;
  }
  return rows;
}

Layout ComputeLayout(const Figure& figure, const std::vector<Axis>& x_axes,
                     const std::vector<Axis>& y_axes) {
  Layout l;
  const double base_width = std::clamp(figure.width, 200, 20000);
  double panel_height = std::clamp(figure.panel_height, 100, 20000);
  // A rotated y label longer than its panel is tall makes every panel taller.
  for (const Panel& panel : figure.panels) {
    panel_height = std::max(panel_height, TextWidth(panel.y_label, 12) + 2 * kTextPad);
  }
  l.panel_height = panel_height;
  l.title_height = figure.title.empty() ? 0 : kFigureTitleHeight;
  // Left margin: y tick labels end 6 px left of the plot and stay clear of the y label.
  double widest_y_tick = 0, widest_x_tick = 0, widest_legend = 0;
  size_t most_entries = 0;
  for (size_t p = 0; p < figure.panels.size(); ++p) {
    for (double t : y_axes[p].ticks) {
      widest_y_tick = std::max(widest_y_tick, TextWidth(FormatTick(t, y_axes[p].step), kTickFont));
    }
    if (!x_axes[p].ticks.empty()) {
      const Axis& ax = x_axes[p];
      widest_x_tick =
          std::max(widest_x_tick, TextWidth(FormatTick(ax.ticks.back(), ax.step), kTickFont));
    }
    size_t entries = 0;
    for (const Series& s : figure.panels[p].series) {
      if (s.name.empty()) continue;
      widest_legend = std::max(widest_legend, LegendTextWidth(s));
      ++entries;
    }
    most_entries = std::max(most_entries, entries);
  }
  l.left = std::max(kMarginLeft, widest_y_tick + 28);
  const double legend_column = kLegendOffset + kLegendSwatch + widest_legend + kLegendPad;
  // The last legend row must end inside its panel.
  const double legend_bottom =
      kMarginTop + 10 + kLegendRow * (static_cast<double>(most_entries) - 1) + 8;
  l.legend_below =
      legend_column > kMaxLegendWidth || (most_entries > 0 && legend_bottom > panel_height);
  double right_margin = std::max(kLegendWidth, legend_column);
  if (l.legend_below) right_margin = std::max(kRightMarginBelow, widest_x_tick / 2 + kTextPad);
  l.width = base_width + (l.left - kMarginLeft);
  if (!l.legend_below) l.width += right_margin - kLegendWidth;
  // Titles and labels wider than the canvas widen it (they are centred, then clamped).
  l.width = std::max(l.width, TextWidth(figure.title, 16, true) + 4 * kTextPad);
  for (const Panel& panel : figure.panels) {
    l.width = std::max(l.width, TextWidth(panel.title, 14, true) + 2 * kTextPad);
    l.width = std::max(l.width, TextWidth(panel.x_label, 12) + 2 * kTextPad);
    if (l.legend_below) {
      for (const Series& s : panel.series) {
        if (s.name.empty()) continue;
        l.width = std::max(l.width, l.left + kLegendSwatch + LegendTextWidth(s) + kTextPad);
      }
    }
  }
  l.right = std::max(l.left + 10, l.width - right_margin);
  double y = l.title_height;
  for (const Panel& panel : figure.panels) {
    l.panel_top.push_back(y);
    const int rows = l.legend_below ? LegendRowsBelow(panel, l.left, l.width - kTextPad) : 0;
    l.legend_rows.push_back(rows);
    y += panel_height + (rows > 0 ? rows * kLegendRow + 4 : 0);
  }
  l.height = figure.panels.empty() ? l.title_height + panel_height : y;
  return l;
}

// The centre of a text `w` wide, as near `x` as the canvas allows.
double CenterInside(double x, double w, double width) {
  return std::clamp(x, w / 2 + kTextPad, std::max(w / 2 + kTextPad, width - w / 2 - kTextPad));
}

void RenderPanel(const Panel& panel, const Layout& layout, size_t index, const Axis& ax,
                 const Axis& ay, std::string& out) {
  const double height = layout.panel_height;
  const double top = layout.panel_top[index];
  const double left = layout.left;
  const double right = layout.right;
  const double plot_top = top + kMarginTop;
  const double plot_bottom = std::max(plot_top + 10, top + height - kMarginBottom);
  auto px = [&](double x) { return left + (x - ax.min) / (ax.max - ax.min) * (right - left); };
  auto py = [&](double y) {
    if (panel.y_log) {
      const double lo = std::log10(ay.min), hi = std::log10(ay.max);
      const double v = y > 0 ? std::log10(y) : lo;
      return plot_bottom - (v - lo) / (hi - lo) * (plot_bottom - plot_top);
    }
    return plot_bottom - (y - ay.min) / (ay.max - ay.min) * (plot_bottom - plot_top);
  };

  out += "<g class=\"panel\">\n";
  if (!panel.title.empty()) {
    const double x =
        CenterInside((left + right) / 2, TextWidth(panel.title, 14, true), layout.width);
    out += "<text class=\"panel-title\" x=\"" + Num(x) + "\" y=\"" + Num(top + 20) +
           "\" text-anchor=\"middle\" font-size=\"14\" font-weight=\"bold\">" +
           EscapeXml(panel.title) + "</text>\n";
  }
  // Grid and ticks.
  for (double t : ax.ticks) {
    const std::string x = Num(px(t));
    out += "<line x1=\"" + x + "\" y1=\"" + Num(plot_top) + "\" x2=\"" + x + "\" y2=\"" +
           Num(plot_bottom) + "\" stroke=\"#e0e0e0\"/>\n";
    out += "<text x=\"" + x + "\" y=\"" + Num(plot_bottom + 16) +
           "\" text-anchor=\"middle\" font-size=\"11\">" + FormatTick(t, ax.step) + "</text>\n";
  }
  for (double t : ay.ticks) {
    const std::string y = Num(py(t));
    out += "<line x1=\"" + Num(left) + "\" y1=\"" + y + "\" x2=\"" + Num(right) + "\" y2=\"" + y +
           "\" stroke=\"#e0e0e0\"/>\n";
    out += "<text x=\"" + Num(left - 6) + "\" y=\"" + Num(py(t) + 4) +
           "\" text-anchor=\"end\" font-size=\"11\">" + FormatTick(t, ay.step) + "</text>\n";
  }
  out += "<rect x=\"" + Num(left) + "\" y=\"" + Num(plot_top) + "\" width=\"" + Num(right - left) +
         "\" height=\"" + Num(plot_bottom - plot_top) + "\" fill=\"none\" stroke=\"#333333\"/>\n";
  if (!panel.x_label.empty()) {
    const double x = CenterInside((left + right) / 2, TextWidth(panel.x_label, 12), layout.width);
    out += "<text class=\"x-label\" x=\"" + Num(x) + "\" y=\"" + Num(plot_bottom + 36) +
           "\" text-anchor=\"middle\" font-size=\"12\">" + EscapeXml(panel.x_label) + "</text>\n";
  }
  if (!panel.y_label.empty()) {
    // Rotated, its width runs along y: kept inside its panel (ComputeLayout made the
    // panel tall enough).
    const double cx = 18,
                 cy = top + CenterInside((plot_top + plot_bottom) / 2 - top,
                                         TextWidth(panel.y_label, 12), layout.panel_height);
    out += "<text class=\"y-label\" x=\"" + Num(cx) + "\" y=\"" + Num(cy) +
           "\" text-anchor=\"middle\" font-size=\"12\" transform=\"rotate(-90 " + Num(cx) + " " +
           Num(cy) + ")\">" + EscapeXml(panel.y_label) + "</text>\n";
  }

  // Series, clipped to the plot area; each run of finite points is one polyline.
  const std::string clip_id = "plot-area-" + std::to_string(static_cast<int>(index));
  out += "<clipPath id=\"" + clip_id + "\"><rect x=\"" + Num(left) + "\" y=\"" + Num(plot_top) +
         "\" width=\"" + Num(right - left) + "\" height=\"" + Num(plot_bottom - plot_top) +
         "\"/></clipPath>\n";
  out += "<g clip-path=\"url(#" + clip_id + ")\">\n";
  int palette_index = 0;
  std::vector<std::string> colors;
  for (const Series& s : panel.series) {
    const std::string color =
        EscapeXml(s.color.empty() ? kPalette[palette_index++ % kPaletteSize] : s.color);
    colors.push_back(color);
    const std::string style = "fill=\"none\" stroke=\"" + color + "\" stroke-width=\"" +
                              Num(s.width) + "\"" + (s.dashed ? " stroke-dasharray=\"6,4\"" : "") +
                              " stroke-linejoin=\"round\"";
    const size_t n = std::min(s.x.size(), s.y.size());
    std::vector<std::pair<double, double>> run;
    auto flush = [&] {
      if (run.size() == 1) {
        out += "<circle class=\"series\" cx=\"" + Num(run[0].first) + "\" cy=\"" +
               Num(run[0].second) + "\" r=\"" + Num(std::max(1.5, s.width)) + "\" fill=\"" + color +
               "\"/>\n";
      } else if (run.size() > 1) {
        out += "<polyline class=\"series\" " + style + " points=\"";
        for (size_t i = 0; i < run.size(); ++i) {
          if (i) out += ' ';
          out += Num(run[i].first) + "," + Num(run[i].second);
        }
        out += "\"/>\n";
      }
      run.clear();
    };
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        flush();
        continue;
      }
      run.emplace_back(px(s.x[i]), py(s.y[i]));
    }
    flush();
  }
  out += "</g>\n";

  // Legend, in the column right of the plot area or in rows below it, so that it never
  // hides data.
  auto entry = [&](size_t i, double lx, double row_y) {
    const Series& s = panel.series[i];
    out += "<line x1=\"" + Num(lx) + "\" y1=\"" + Num(row_y) + "\" x2=\"" + Num(lx + 24) +
           "\" y2=\"" + Num(row_y) + "\" stroke=\"" + colors[i] + "\" stroke-width=\"" +
           Num(std::max(2.0, s.width)) + "\"" + (s.dashed ? " stroke-dasharray=\"6,4\"" : "") +
           "/>\n";
    out += "<text class=\"legend\" x=\"" + Num(lx + kLegendSwatch) + "\" y=\"" + Num(row_y + 4) +
           "\" font-size=\"11\">" + EscapeXml(s.name) + "</text>\n";
  };
  if (!layout.legend_below) {
    double row_y = plot_top + 10;
    for (size_t i = 0; i < panel.series.size(); ++i) {
      if (panel.series[i].name.empty()) continue;
      entry(i, right + kLegendOffset, row_y);
      row_y += kLegendRow;
    }
  } else {
    // Rows under the x label, flowing like LegendRowsBelow() counted them.
    const double limit = layout.width - kTextPad;
    double row_y = top + height + 8 - kLegendRow;
    double x = limit;
    for (size_t i = 0; i < panel.series.size(); ++i) {
      if (panel.series[i].name.empty()) continue;
      const double w = kLegendSwatch + LegendTextWidth(panel.series[i]);
      if (x > left && x + w > limit) {
        row_y += kLegendRow;
        x = left;
      }
      entry(i, x, row_y);
      x += w + kLegendGap;
    }
  }
  out += "</g>\n";
}

}  // namespace

Axis LogAxis(double lo, double hi) {
  if (!(lo > 0) || !(hi > 0) || !std::isfinite(lo) || !std::isfinite(hi) || lo > hi) {
    lo = 0.1;
    hi = 10;
  }
  int first = static_cast<int>(std::floor(std::log10(lo) + 1e-9));
  int last = static_cast<int>(std::ceil(std::log10(hi) - 1e-9));
  first = std::clamp(first, -300, 300);
  last = std::clamp(last, first + 1, 301);
  Axis axis;
  axis.step = 0;
  axis.min = std::pow(10.0, first);
  axis.max = std::pow(10.0, last);
  const bool minor = last - first <= 3;
  for (int d = first; d <= last; ++d) {
    const double decade = std::pow(10.0, d);
    axis.ticks.push_back(decade);
    if (minor && d < last) {
      axis.ticks.push_back(2 * decade);
      axis.ticks.push_back(5 * decade);
    }
  }
  return axis;
}

Axis NiceAxis(double lo, double hi, int target_ticks) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi) {
    lo = 0;
    hi = 1;
  }
  if (lo == hi) {
    // A constant: a range of 10% of the value (or 1 around 0) keeps it mid-panel.
    const double pad = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= pad;
    hi += pad;
  }
  // Halving before subtracting keeps the span finite even for +-DBL_MAX.
  const double span = (hi / 2 - lo / 2) * 2;
  target_ticks = std::max(target_ticks, 1);
  double raw = span / target_ticks;
  if (!std::isfinite(raw) || raw <= 0) raw = std::numeric_limits<double>::max() / 16;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double fraction = raw / magnitude;
  const double nice = fraction <= 1 ? 1 : fraction <= 2 ? 2 : fraction <= 5 ? 5 : 10;
  Axis axis;
  axis.step = nice * magnitude;
  axis.min = std::floor(lo / axis.step) * axis.step;
  axis.max = std::ceil(hi / axis.step) * axis.step;
  if (!std::isfinite(axis.min) || !std::isfinite(axis.max) || !(axis.max > axis.min)) {
    axis.min = lo;
    axis.max = hi;
  }
  // Integer tick indices avoid accumulating rounding; the count is bounded by design
  // (about target_ticks + 2), the cap only guards against pathological input.
  const double count = std::round(axis.max / axis.step - axis.min / axis.step);
  for (int i = 0; i <= count && i <= 1000; ++i) {
    double t = axis.min + i * axis.step;
    if (std::abs(t) < axis.step * 1e-9) t = 0;
    axis.ticks.push_back(t);
  }
  return axis;
}

std::string FormatTick(double value, double step) {
  if (!std::isfinite(value)) return "";
  if (step == 0) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%g", value);
    return buf;
  }
  int decimals = 0;
  if (step > 0 && std::isfinite(step)) {
    decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 12);
  }
  char buf[64];
  if (std::abs(value) >= 1e7 || (value != 0 && std::abs(value) < 1e-6 && decimals > 6)) {
    std::snprintf(buf, sizeof(buf), "%.3g", value);
  } else {
    std::snprintf(buf, sizeof(buf), "%.*f", decimals, value);
  }
  std::string s(buf);
  if (s.find_first_not_of("-0.") == std::string::npos && s[0] == '-') s.erase(0, 1);
  return s;
}

std::string EscapeXml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // Control characters other than tab and newline are not allowed in XML 1.0.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') {
          out += ' ';
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string RenderSvg(const Figure& figure) {
  std::vector<Axis> x_axes, y_axes;
  for (const Panel& panel : figure.panels) {
    const PanelRanges ranges = DataRanges(panel);
    x_axes.push_back(AxisFor(ranges.x));
    if (panel.y_log) {
      y_axes.push_back(ranges.y.empty() ? LogAxis(0.1, 10) : LogAxis(ranges.y.lo, ranges.y.hi));
    } else {
      y_axes.push_back(AxisFor(ranges.y));
    }
  }
  const Layout layout = ComputeLayout(figure, x_axes, y_axes);
  const double width = layout.width, height = layout.height;
  std::string out;
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + Num(width) + "\" height=\"" +
         Num(height) + "\" viewBox=\"0 0 " + Num(width) + " " + Num(height) +
         "\" font-family=\"Helvetica, Arial, sans-serif\">\n";
  out += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!figure.title.empty()) {
    out += "<text class=\"figure-title\" x=\"" + Num(width / 2) +
           "\" y=\"22\" text-anchor=\"middle\" font-size=\"16\" font-weight=\"bold\">" +
           EscapeXml(figure.title) + "</text>\n";
  }
  for (size_t p = 0; p < figure.panels.size(); ++p) {
    RenderPanel(figure.panels[p], layout, p, x_axes[p], y_axes[p], out);
  }
  out += "</svg>\n";
  return out;
}

namespace {

void AppendCsvField(std::string_view text, std::string& out) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) {
    out += text;
    return;
  }
  out += '"';
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

void AppendCsvNumber(double value, std::string& out) {
  if (!std::isfinite(value)) return;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", value);
  out += buf;
}

}  // namespace

std::string RenderCsv(const Figure& figure) {
  std::string out = "panel,series,x_label,y_label,x,y\n";
  for (const Panel& panel : figure.panels) {
    for (const Series& series : panel.series) {
      const size_t n = std::min(series.x.size(), series.y.size());
      for (size_t i = 0; i < n; ++i) {
        AppendCsvField(panel.title, out);
        out += ',';
        AppendCsvField(series.name, out);
        out += ',';
        AppendCsvField(panel.x_label, out);
        out += ',';
        AppendCsvField(panel.y_label, out);
        out += ',';
        AppendCsvNumber(series.x[i], out);
        out += ',';
        AppendCsvNumber(series.y[i], out);
        out += '\n';
      }
    }
  }
  return out;
}

std::string CsvPathFor(const std::string& svg_path) {
  return std::filesystem::path(svg_path).replace_extension(".csv").string();
}

bool WriteSvg(const std::string& path, const Figure& figure, std::string* error) {
  return util::WriteFileAtomically(path, RenderSvg(figure), error) &&
         util::WriteFileAtomically(CsvPathFor(path), RenderCsv(figure), error);
}

}  // namespace softarm::plot
