// SPDX-License-Identifier: MIT
// SvgPlot: stacked time-series panels rendered as a standalone SVG document.
#pragma once

#include <string>
#include <vector>

namespace quatd::quatctl {

struct Series {
  std::string name;
  std::string color;  ///< any SVG colour, e.g. "#1f77b4"
  bool dashed = false;
  std::vector<double> t;  ///< s
  std::vector<double> y;  ///< panel units; NaN breaks the line
  /// A jump larger than this (in y units) breaks the line instead of drawing across the plot,
  /// e.g. 180 for angles that wrap at ±180°. 0 = never break.
  double wrap_break = 0.0;
};

struct Panel {
  std::string title;
  std::string y_label;
  std::vector<Series> series;
  /// Fixed y range (e.g. −180..180 for wrapping angles); automatic when lo ≥ hi.
  double y_lo = 0.0;
  double y_hi = 0.0;
};

/// Renders panels stacked vertically over a shared time axis. Long series are thinned to at
/// most `max_points` per series, keeping each bucket's minimum and maximum so that spikes stay
/// visible.
std::string render_svg(const std::string& title, const std::vector<Panel>& panels,
                       std::size_t max_points = 1500);

}  // namespace quatd::quatctl
