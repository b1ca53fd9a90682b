// SPDX-License-Identifier: MIT
// quatctl plot through the real binary; the SVG is rendered by an independent renderer
// (rsvg-convert) to prove it is a valid image.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli.hpp"
#include "temp_file.hpp"

namespace quatd::testing {
namespace {

using ::testing::HasSubstr;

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

TEST(QuatctlPlot, FileWithoutOrientationOrImuColumnsIsAnError) {
  TempDir dir;
  const std::string in = dir.write("x.csv", "t,foo\n0,1\n");
  const auto r = quatctl({"plot", in, "-o", dir.file("x.svg")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("neither a raw IMU log"));
}

}  // namespace
}  // namespace quatd::testing
