// SPDX-License-Identifier: MIT
// A small SVG writer for quatctl plot: axes with "nice" tick steps, polylines, a legend. Text
// is XML-escaped because series and titles may come from file names.
#include "svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace quatd::quatctl {
namespace {

constexpr double kWidth = 1000;
constexpr double kPanelHeight = 260;
constexpr double kLeft = 70, kRight = 190, kTop = 50, kGap = 40, kBottom = 45;

std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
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
      default:
        // Control characters are not allowed in XML 1.0 text.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t') out += c;
    }
  }
  return out;
}

// A step of 1, 2 or 5 × 10^k giving about `target` ticks over the span.
double nice_step(double span, int target) {
  if (!(span > 0)) return 1.0;
  const double raw = span / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  [[nodiscard]] bool valid() const { return lo <= hi; }
};

// Indices to draw: every point when short, else per bucket the first, min and max.
std::vector<std::size_t> thin(const Series& s, std::size_t max_points) {
  std::vector<std::size_t> idx;
  const std::size_t n = std::min(s.t.size(), s.y.size());
  if (n <= max_points) {
    for (std::size_t i = 0; i < n; ++i)
      idx.push_back(i);
    return idx;
  }
  const std::size_t buckets = std::max<std::size_t>(1, max_points / 3);
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t from = b * n / buckets, to = (b + 1) * n / buckets;
    std::size_t lo = from, hi = from;
    for (std::size_t i = from; i < to; ++i) {
      if (s.y[i] < s.y[lo] || std::isnan(s.y[lo])) lo = i;
      if (s.y[i] > s.y[hi] || std::isnan(s.y[hi])) hi = i;
    }
    idx.push_back(from);
    idx.push_back(std::min(lo, hi));
    idx.push_back(std::max(lo, hi));
  }
  std::sort(idx.begin(), idx.end());
  idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
  return idx;
}

}  // namespace

std::string render_svg(const std::string& title, const std::vector<Panel>& panels,
                       std::size_t max_points) {
  Range tr;
  for (const auto& p : panels) {
    for (const auto& s : p.series) {
      for (const double t : s.t)
        tr.add(t);
    }
  }
  if (!tr.valid()) tr = {0.0, 1.0};
  if (tr.hi == tr.lo) tr.hi = tr.lo + 1.0;
  const double plot_w = kWidth - kLeft - kRight;
  const double height =
      kTop + static_cast<double>(panels.size()) * (kPanelHeight + kGap) + kBottom - kGap;

  std::string out;
  auto o = std::back_inserter(out);
  fmt::format_to(o,
                 "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                 "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
                 "viewBox=\"0 0 {0} {1}\" font-family=\"sans-serif\" font-size=\"12\">\n"
                 "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
                 "<text x=\"{2}\" y=\"28\" font-size=\"16\" font-weight=\"bold\">{3}</text>\n",
                 kWidth, height, kLeft, escape(title));
  const auto x_of = [&](double t) { return kLeft + (t - tr.lo) / (tr.hi - tr.lo) * plot_w; };

  for (std::size_t pi = 0; pi < panels.size(); ++pi) {
    const Panel& p = panels[pi];
    const double top = kTop + static_cast<double>(pi) * (kPanelHeight + kGap);
    Range yr;
    for (const auto& s : p.series) {
      for (const double v : s.y)
        yr.add(v);
    }
    if (p.y_lo < p.y_hi) yr = {p.y_lo, p.y_hi};
    if (!yr.valid()) yr = {-1.0, 1.0};
    if (yr.hi - yr.lo < 1e-9) {
      yr.lo -= 1.0;
      yr.hi += 1.0;
    }
    const double ystep = nice_step(yr.hi - yr.lo, 5);
    yr.lo = std::floor(yr.lo / ystep) * ystep;
    yr.hi = std::ceil(yr.hi / ystep) * ystep;
    const auto y_of = [&](double v) {
      return top + kPanelHeight - (v - yr.lo) / (yr.hi - yr.lo) * kPanelHeight;
    };
    fmt::format_to(o,
                   "<g>\n<text x=\"{}\" y=\"{}\" font-weight=\"bold\">{}</text>\n"
                   "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" "
                   "stroke=\"#444\"/>\n",
                   kLeft, top - 6, escape(p.title), kLeft, top, plot_w, kPanelHeight);
    for (double v = yr.lo; v <= yr.hi + ystep * 1e-6; v += ystep) {
      fmt::format_to(o,
                     "<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"#ddd\"/>"
                     "<text x=\"{3}\" y=\"{4:.1f}\" text-anchor=\"end\">{5:g}</text>\n",
                     kLeft, y_of(v), kLeft + plot_w, kLeft - 6, y_of(v) + 4,
                     std::abs(v) < ystep * 1e-6 ? 0.0 : v);
    }
    const double tstep = nice_step(tr.hi - tr.lo, 10);
    for (double t = std::ceil(tr.lo / tstep) * tstep; t <= tr.hi; t += tstep) {
      fmt::format_to(o,
                     "<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#eee\"/>"
                     "<text x=\"{0:.1f}\" y=\"{3}\" text-anchor=\"middle\">{4:g}</text>\n",
                     x_of(t), top, top + kPanelHeight, top + kPanelHeight + 15, t);
    }
    fmt::format_to(o,
                   "<text transform=\"translate({},{}) rotate(-90)\" text-anchor=\"middle\">{}"
                   "</text>\n",
                   18, top + kPanelHeight / 2, escape(p.y_label));
    for (std::size_t si = 0; si < p.series.size(); ++si) {
      const Series& s = p.series[si];
      const std::string style =
          fmt::format("fill=\"none\" stroke=\"{}\" stroke-width=\"1.2\"{}", escape(s.color),
                      s.dashed ? " stroke-dasharray=\"5,3\"" : "");
      std::string points;
      double prev = std::nan("");
      auto flush = [&] {
        if (!points.empty()) fmt::format_to(o, "<polyline {} points=\"{}\"/>\n", style, points);
        points.clear();
      };
      for (const std::size_t i : thin(s, max_points)) {
        const double v = s.y[i];
        if (!std::isfinite(v) || !std::isfinite(s.t[i])) {
          flush();
          prev = std::nan("");
          continue;
        }
        if (s.wrap_break > 0 && std::isfinite(prev) && std::abs(v - prev) > s.wrap_break) flush();
        fmt::format_to(std::back_inserter(points), "{:.1f},{:.1f} ", x_of(s.t[i]), y_of(v));
        prev = v;
      }
      flush();
      const double ly = top + 14 + static_cast<double>(si) * 18;
      fmt::format_to(o,
                     "<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" {3}/>"
                     "<text x=\"{4}\" y=\"{5}\">{6}</text>\n",
                     kLeft + plot_w + 12, ly, kLeft + plot_w + 36, style, kLeft + plot_w + 42,
                     ly + 4, escape(s.name));
    }
    out += "</g>\n";
  }
  fmt::format_to(o, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">time [s]</text>\n</svg>\n",
                 kLeft + plot_w / 2, height - 8);
  return out;
}

}  // namespace quatd::quatctl
