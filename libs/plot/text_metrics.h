// Text extents for the SVG writer: how wide a string set in the charts' font will be,
// so that legends, titles and labels can be laid out to fit instead of being cut.
//
// Contract: pure functions. The widths are DejaVu Sans's advance widths (regular and
// bold, ASCII 32..126, read from the font's hmtx table; 2048 units per em). DejaVu Sans
// is what "sans-serif" resolves to on most Linux systems and is wider than Helvetica and
// Arial for every ASCII character, so a layout that fits these widths fits whichever of
// the charts' font-family list the viewer picks. Kerning is ignored (it only narrows).
// Characters outside ASCII count one em each (a safe upper bound for Latin text); UTF-8
// continuation bytes count nothing. Never fails; an empty string is 0 wide.
#ifndef SOFTARM_LIBS_PLOT_TEXT_METRICS_H_
#define SOFTARM_LIBS_PLOT_TEXT_METRICS_H_

#include <string_view>

namespace softarm::plot {

// Advance width in pixels of `text` at `font_px` (the SVG font-size).
double TextWidth(std::string_view text, double font_px, bool bold = false);

// Vertical extents of a line at `font_px` relative to its baseline: how far glyphs may
// reach above it (ascent) and below it (descent), in pixels (the font's hhea metrics).
double TextAscent(double font_px);
double TextDescent(double font_px);

}  // namespace softarm::plot

#endif  // SOFTARM_LIBS_PLOT_TEXT_METRICS_H_
