// SPDX-License-Identifier: MIT
// quatctl simulate through the real binary: defaults, metadata, exit codes, and a log that
// quatctl fuse reads and scores against its truth.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <utility>
#include <vector>

#include "cli.hpp"
#include "quatd/recording/reader.hpp"
#include "temp_file.hpp"

namespace quatd::testing {
namespace {

using ::testing::HasSubstr;

TEST(QuatctlSimulate, WritesADefaultLogWithTruthAndMetadata) {
  TempDir dir;
  const std::string out = dir.file("s.csv");
  const auto r = quatctl({"simulate", "-o", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  recording::Reader in(out);
  EXPECT_EQ(in.header().columns,
            (std::vector<std::string>{"t", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my", "mz",
                                      "qw", "qx", "qy", "qz"}));
  EXPECT_THAT(in.header().meta("source").value_or(""), HasSubstr("quatctl simulate"));
  EXPECT_EQ(in.header().meta("rate_hz"), "100");
  EXPECT_EQ(in.header().meta("motion"), "sine");
  EXPECT_EQ(in.header().meta("seed"), "1");
  std::size_t n = 0;
  while (in.next())
    ++n;
  EXPECT_EQ(n, 6000u);  // 60 s at 100 Hz
}

TEST(QuatctlSimulate, SameSeedSameLogAndNoMagDropsTheColumns) {
  TempDir dir;
  const auto a = dir.file("a.csv"), b = dir.file("b.csv"), c = dir.file("c.csv");
  ASSERT_EQ(quatctl({"simulate", "--motion", "random", "--duration", "3", "-o", a}).exit_code, 0);
  ASSERT_EQ(quatctl({"simulate", "--motion", "random", "--duration", "3", "-o", b}).exit_code, 0);
  EXPECT_EQ(read_file(a), read_file(b));
  ASSERT_EQ(
      quatctl({"simulate", "--no-mag", "--seed", "9", "--rate", "50", "--duration", "2", "-o", c})
          .exit_code,
      0);
  recording::Reader in(c);
  EXPECT_FALSE(in.header().index("mx"));
  EXPECT_EQ(in.header().meta("seed"), "9");
}

TEST(QuatctlSimulate, BadValuesExitTwoNamingTheOption) {
  TempDir dir;
  const std::string out = dir.file("o.csv");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--rate", "abc"}, "--rate"},        {{"--rate", "0"}, "--rate"},
      {{"--motion", "wobble"}, "--motion"}, {{"--duration", "-1"}, "--duration"},
      {{"--seed", "x"}, "--seed"},          {{"--noise", "loud"}, "--noise"},
      {{"--set", "colour=red"}, "colour"},  {{"--set", "axis=1,2"}, "axis"},
      {{"--set", "nokey"}, "--set"},
  };
  for (const auto& [args, name] : cases) {
    std::vector<std::string> argv{"simulate", "-o", out};
    argv.insert(argv.end(), args.begin(), args.end());
    const auto r = quatctl(argv);
    EXPECT_EQ(r.exit_code, 2) << args[0] << " " << args[1];
    EXPECT_THAT(r.err, HasSubstr(name)) << args[0] << " " << args[1];
  }
}

TEST(QuatctlSimulate, NoiseFreeLogFusesToItsTruth) {
  TempDir dir;
  const std::string log = dir.file("s.csv");
  ASSERT_EQ(quatctl({"simulate", "--noise", "none", "--duration", "20", "-o", log}).exit_code, 0);
  const auto r = quatctl({"fuse", log, "-o", dir.file("q.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::smatch m;
  ASSERT_TRUE(
      std::regex_search(r.err, m, std::regex(R"(RMS over 2000 rows\): total ([0-9.]+) deg)")))
      << r.err;
  EXPECT_LT(std::stod(m[1]), 0.5);  // perfect sensors: every correction points at the truth
}

}  // namespace
}  // namespace quatd::testing
