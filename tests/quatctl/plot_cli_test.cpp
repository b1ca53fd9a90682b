// SPDX-License-Identifier: MIT
// quatctl plot through the real binary; the SVG is rendered by an independent renderer
// (rsvg-convert) to prove it is a valid image.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "quatd/fusion/quaternion.hpp"
#include "temp_file.hpp"

namespace quatd::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1))
    ++n;
  return n;
}

void expect_renders(const std::string& svg_path, const TempDir& dir) {
  const std::string png = dir.file("render.png");
  const auto r = run_process({"/usr/bin/rsvg-convert", svg_path, "-o", png});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file(png).substr(0, 8), "\x89PNG\r\n\x1a\n");
}

TEST(QuatctlPlot, RawLogWithTruthGivesFourPanelsAndAValidImage) {
  TempDir dir;
  const std::string svg = dir.file("p.svg");
  const auto r = quatctl({"plot", kExcerpt, "-o", svg});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string s = read_file(svg);
  EXPECT_THAT(s, HasSubstr("Error vs truth"));
  EXPECT_EQ(count(s, "<g>"), 4);
  EXPECT_THAT(s, HasSubstr("stroke-dasharray"));  // the truth
  expect_renders(svg, dir);
}

TEST(QuatctlPlot, OutputFileWithSeparateTruth) {
  TempDir dir;
  const std::string out = dir.file("o.csv");
  ASSERT_EQ(quatctl({"fuse", kExcerpt, "-o", out, "-q"}).exit_code, 0);
  const std::string svg = dir.file("o.svg");
  const auto r = quatctl({"plot", out, "--truth", kExcerpt, "-o", svg, "--title", "a<b"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string s = read_file(svg);
  EXPECT_EQ(count(s, "<g>"), 4);
  EXPECT_THAT(s, HasSubstr("a&lt;b"));
  expect_renders(svg, dir);
}

TEST(QuatctlPlot, OutputWithoutTruthHasNoErrorPanel) {
  TempDir dir;
  const std::string out = dir.file("o.csv");
  ASSERT_EQ(quatctl({"fuse", kExcerpt, "-o", out, "-q"}).exit_code, 0);
  const std::string svg = dir.file("o.svg");
  ASSERT_EQ(quatctl({"plot", out, "-o", svg}).exit_code, 0);
  const std::string s = read_file(svg);
  EXPECT_EQ(count(s, "<g>"), 3);
  EXPECT_EQ(s.find("Error vs truth"), std::string::npos);
  expect_renders(svg, dir);
}

TEST(QuatctlPlot, MismatchedTruthRowsAreAnError) {
  TempDir dir;
  const std::string out = dir.write("o.csv", "t,qw,qx,qy,qz\n0,1,0,0,0\n1,1,0,0,0\n");
  const auto r = quatctl({"plot", out, "--truth", kExcerpt, "-o", dir.file("x.svg")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("not the same samples"));
}

TEST(QuatctlPlot, AnOutputThatIsTheInputOrTheTruthIsRefused) {
  TempDir dir;
  const std::string out = dir.write("o.csv", "t,qw,qx,qy,qz\n0,1,0,0,0\n1,1,0,0,0\n");
  const std::string truth = dir.write("truth.csv", read_file(out));
  for (const auto& target : {out, truth}) {
    const auto r = quatctl({"plot", out, "--truth", truth, "-o", target});
    EXPECT_EQ(r.exit_code, 2) << target;
    EXPECT_THAT(r.err, HasSubstr("would destroy the input"));
  }
  EXPECT_EQ(read_file(out), "t,qw,qx,qy,qz\n0,1,0,0,0\n1,1,0,0,0\n");
  EXPECT_EQ(read_file(truth), read_file(out));
}

// The SVG of the panel whose title starts with `title` (panels are <g> groups).
std::string panel(const std::string& svg, const std::string& title) {
  const std::size_t t = svg.find(">" + title);
  if (t == std::string::npos) return "";
  const std::size_t end = svg.find("</g>", t);
  return svg.substr(t, end == std::string::npos ? std::string::npos : end - t);
}

// yaw 30°, roll 20°, pitch sweeping 0 → 89.5° → 0 over 2 s at 100 Hz, each a quaternion row.
std::string pitch_sweep() {
  std::string text = "t,qw,qx,qy,qz\n";
  for (int i = 0; i <= 200; ++i) {
    const double t = i * 0.01;
    const double pitch = 89.5 * std::sin(std::numbers::pi * t / 2.0) * std::numbers::pi / 180.0;
    const auto q = fusion::from_euler(
        {30.0 * std::numbers::pi / 180.0, pitch, 20.0 * std::numbers::pi / 180.0});
    text += fmt::format("{},{},{},{},{}\n", t, q.w, q.x, q.y, q.z);
  }
  return text;
}

TEST(QuatctlPlot, YawAndRollAreLeftOutNearGimbalLockAndSaySo) {
  TempDir dir;
  const std::string svg = dir.file("g.svg");
  ASSERT_EQ(quatctl({"plot", dir.write("o.csv", pitch_sweep()), "-o", svg}).exit_code, 0);
  const std::string s = read_file(svg);
  const std::string yaw = panel(s, "Yaw"), roll = panel(s, "Roll"), pitch = panel(s, "Pitch");
  EXPECT_THAT(yaw, HasSubstr("gimbal lock"));
  EXPECT_THAT(roll, HasSubstr("gimbal lock"));
  // The line breaks where |pitch| > 85° and resumes after it; pitch itself is whole.
  EXPECT_EQ(count(yaw, "<polyline"), 2);
  EXPECT_EQ(count(roll, "<polyline"), 2);
  EXPECT_EQ(count(pitch, "<polyline"), 1);
  expect_renders(svg, dir);

  // Away from ±90° nothing is left out and no note is made.
  std::string level = "t,qw,qx,qy,qz\n";
  const auto q = fusion::from_euler({0.5, 0.6, 0.2});  // pitch 34°
  for (int i = 0; i <= 100; ++i)
    level += fmt::format("{},{},{},{},{}\n", i * 0.01, q.w, q.x, q.y, q.z);
  const std::string flat = dir.file("f.svg");
  ASSERT_EQ(quatctl({"plot", dir.write("l.csv", level), "-o", flat}).exit_code, 0);
  EXPECT_EQ(read_file(flat).find("gimbal lock"), std::string::npos);
  EXPECT_EQ(count(panel(read_file(flat), "Yaw"), "<polyline"), 1);
}

TEST(QuatctlPlot, AngleRangesFollowTheDataSoSmallMotionIsVisible) {
  TempDir dir;
  std::string text = "t,qw,qx,qy,qz\n";
  for (int i = 0; i <= 100; ++i) {
    const double roll = (3.0 + 0.5 * std::sin(i * 0.1)) * std::numbers::pi / 180.0;
    const auto q = fusion::from_euler({0.0, 0.0, roll});
    text += fmt::format("{},{},{},{},{}\n", i * 0.01, q.w, q.x, q.y, q.z);
  }
  const std::string svg = dir.file("r.svg");
  ASSERT_EQ(quatctl({"plot", dir.write("o.csv", text), "-o", svg}).exit_code, 0);
  const std::string roll = panel(read_file(svg), "Roll");
  ASSERT_FALSE(roll.empty());
  // Roll between 2.5° and 3.5°: the axis is labelled in those degrees, not ±180.
  EXPECT_THAT(roll, Not(HasSubstr(">180<")));
  EXPECT_THAT(roll, Not(HasSubstr(">-180<")));
  EXPECT_THAT(roll, HasSubstr(">3<"));
}

TEST(QuatctlPlot, FileWithoutOrientationOrImuColumnsIsAnError) {
  TempDir dir;
  const std::string in = dir.write("x.csv", "t,foo\n0,1\n");
  const auto r = quatctl({"plot", in, "-o", dir.file("x.svg")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("neither a raw IMU log"));
}

}  // namespace
}  // namespace quatd::testing
