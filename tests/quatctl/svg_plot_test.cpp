// SPDX-License-Identifier: MIT
#include "svg_plot.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace quatd::quatctl {
namespace {

using ::testing::HasSubstr;

int count_polylines(const std::string& svg) {
  int n = 0;
  for (std::size_t p = svg.find("<polyline"); p != std::string::npos;
       p = svg.find("<polyline", p + 1))
    ++n;
  return n;
}

TEST(SvgPlot, EscapesTextAndDropsControlCharacters) {
  const std::string svg = render_svg("x & <y> \"z\"\x01", {Panel{"p<1>", "deg", {}}});
  EXPECT_THAT(svg, HasSubstr("x &amp; &lt;y&gt; &quot;z&quot;</text>"));
  EXPECT_THAT(svg, HasSubstr("p&lt;1&gt;"));
  EXPECT_EQ(svg.find('\x01'), std::string::npos);
}

TEST(SvgPlot, ThinningKeepsASpike) {
  Series s{"s", "#000", false, {}, {}, 0.0};
  for (int i = 0; i < 100000; ++i) {
    s.t.push_back(i * 0.001);
    s.y.push_back(i == 54321 ? 100.0 : 0.0);
  }
  const std::string svg = render_svg("t", {Panel{"p", "u", {s}}}, 300);
  // The spike is the panel's maximum, so it is drawn at the top edge of the plot area (y=50).
  EXPECT_THAT(svg, HasSubstr(",50.0 "));
  EXPECT_LT(svg.size(), 40000u);
}

TEST(SvgPlot, NanAndWrapJumpsBreakTheLine) {
  Series s{"s", "#000", false, {0, 1, 2, 3, 4}, {0, 1, std::nan(""), 1, 0}, 0.0};
  EXPECT_EQ(count_polylines(render_svg("t", {Panel{"p", "u", {s}}})), 2);
  Series w{"w", "#000", false, {0, 1, 2, 3}, {170, 179, -179, -170}, 180.0};
  EXPECT_EQ(count_polylines(render_svg("t", {Panel{"p", "u", {w}}})), 2);
}

}  // namespace
}  // namespace quatd::quatctl
