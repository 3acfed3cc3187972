// Test helper: finds every <text> element of an SVG document that would reach outside
// the viewBox, measured with the same width table as the chart writer
// (libs/plot/text_metrics.h). Reads the x, y, text-anchor, font-size, font-weight and a
// rotate(a cx cy) transform of each element, as libs/plot/svg_chart.cc writes them.
#ifndef SOFTARM_TESTS_PLOT_SVG_TEXT_BOUNDS_H_
#define SOFTARM_TESTS_PLOT_SVG_TEXT_BOUNDS_H_

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "libs/plot/text_metrics.h"

namespace softarm::plot::testing {

// The value of attribute `name` in the tag text `tag`, or "" when absent.
inline std::string Attribute(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const size_t at = tag.find(key);
  if (at == std::string::npos) return "";
  const size_t begin = at + key.size();
  return tag.substr(begin, tag.find('"', begin) - begin);
}

inline std::string Unescape(std::string s) {
  const std::pair<const char*, const char*> entities[] = {
      {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&apos;", "'"}, {"&amp;", "&"}};
  for (const auto& [from, to] : entities) {
    for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + 1)) {
      s.replace(at, std::string(from).size(), to);
    }
  }
  return s;
}

struct TextBox {
  std::string text;
  double x0, y0, x1, y1;
};

// Every <text> element's box in canvas coordinates.
inline std::vector<TextBox> TextBoxes(const std::string& svg) {
  std::vector<TextBox> boxes;
  for (size_t at = svg.find("<text"); at != std::string::npos; at = svg.find("<text", at + 1)) {
    const size_t tag_end = svg.find('>', at);
    const size_t close = svg.find("</text>", tag_end);
    if (tag_end == std::string::npos || close == std::string::npos) break;
    const std::string tag = svg.substr(at, tag_end - at);
    const std::string text = Unescape(svg.substr(tag_end + 1, close - tag_end - 1));
    const double x = std::atof(Attribute(tag, "x").c_str());
    const double y = std::atof(Attribute(tag, "y").c_str());
    const std::string size = Attribute(tag, "font-size");
    const double font = size.empty() ? 16 : std::atof(size.c_str());
    const bool bold = Attribute(tag, "font-weight") == "bold";
    const std::string anchor = Attribute(tag, "text-anchor");
    const double w = TextWidth(text, font, bold);
    const double start = anchor == "middle" ? x - w / 2 : anchor == "end" ? x - w : x;
    TextBox b{text, start, y - TextAscent(font), start + w, y + TextDescent(font)};
    double angle = 0, cx = 0, cy = 0;
    const std::string transform = Attribute(tag, "transform");
    if (!transform.empty() &&
        std::sscanf(transform.c_str(), "rotate(%lf %lf %lf)", &angle, &cx, &cy) == 3) {
      // Rotate the box's corners about (cx, cy); SVG's y axis points down.
      const double a = angle * M_PI / 180, c = std::cos(a), s = std::sin(a);
      double xs[4], ys[4];
      const double px[4] = {b.x0, b.x1, b.x0, b.x1}, py[4] = {b.y0, b.y0, b.y1, b.y1};
      for (int i = 0; i < 4; ++i) {
        xs[i] = cx + (px[i] - cx) * c - (py[i] - cy) * s;
        ys[i] = cy + (px[i] - cx) * s + (py[i] - cy) * c;
      }
      b.x0 = *std::min_element(xs, xs + 4);
      b.x1 = *std::max_element(xs, xs + 4);
      b.y0 = *std::min_element(ys, ys + 4);
      b.y1 = *std::max_element(ys, ys + 4);
    }
    boxes.push_back(b);
  }
  return boxes;
}

// One line per text element outside the viewBox ("" when all fit), e.g.
// "'steady-state mean (mm)' spans x 772..905 of 0..900".
inline std::string TextOutsideViewBox(const std::string& svg) {
  double vx = 0, vy = 0, vw = 0, vh = 0;
  const std::string view = Attribute(svg.substr(0, svg.find('>', svg.find("<svg"))), "viewBox");
  if (std::sscanf(view.c_str(), "%lf %lf %lf %lf", &vx, &vy, &vw, &vh) != 4) return "no viewBox";
  std::string problems;
  constexpr double kSlack = 0.01;  // the writer rounds coordinates to 0.01
  for (const TextBox& b : TextBoxes(svg)) {
    if (b.x0 < vx - kSlack || b.x1 > vx + vw + kSlack || b.y0 < vy - kSlack ||
        b.y1 > vy + vh + kSlack) {
      char line[512];
      std::snprintf(line, sizeof(line), "'%s' spans x %.1f..%.1f, y %.1f..%.1f of %g x %g\n",
                    b.text.c_str(), b.x0, b.x1, b.y0, b.y1, vw, vh);
      problems += line;
    }
  }
  return problems;
}

}  // namespace softarm::plot::testing

#endif  // SOFTARM_TESTS_PLOT_SVG_TEXT_BOUNDS_H_
