// SPDX-License-Identifier: MIT
// quatctl eval through the real binary: what it scores, the JSON form, and the errors it must
// name. The inputs are written here with exactly known errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "temp_file.hpp"

namespace quatd::testing {
namespace {

using ::testing::HasSubstr;

// Identity truth; the first row is rest (movement 0), the fourth has no truth.
constexpr const char* kTruth =
    "# hand-written truth\n"
    "t,gx,gy,gz,ax,ay,az,qw,qx,qy,qz,movement\n"
    "0.000000,0,0,0,0,0,9.81,1,0,0,0,0\n"
    "0.010000,0,0,0,0,0,9.81,1,0,0,0,1\n"
    "0.020000,0,0,0,0,0,9.81,1,0,0,0,1\n"
    "0.030000,0,0,0,0,0,9.81,,,,,1\n"
    "0.040000,0,0,0,0,0,9.81,1,0,0,0,1\n";
// 10° about the vertical on every row, 90° on the rest row (which must not count).
constexpr const char* kHeading10 =
    "t,qw,qx,qy,qz\n"
    "0.000000,0.7071067811865476,0,0,0.7071067811865476\n"
    "0.010000,0.9961946980917455,0,0,0.08715574274765817\n"
    "0.020000,0.9961946980917455,0,0,0.08715574274765817\n"
    "0.030000,0.9961946980917455,0,0,0.08715574274765817\n"
    "0.040000,0.9961946980917455,0,0,0.08715574274765817\n";

TEST(QuatctlEval, ScoresOnlyMovementRowsWithTruth) {
  TempDir dir;
  const auto r =
      quatctl({"eval", dir.write("out.csv", kHeading10), dir.write("truth.csv", kTruth), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rows"], 5);
  EXPECT_EQ(j["scored"], 3);
  EXPECT_EQ(j["skipped_no_truth"], 1);
  EXPECT_NEAR(j["heading_deg"].get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(j["total_deg"].get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(j["inclination_deg"].get<double>(), 0.0, 1e-9);
}

// The 10° heading error against bounds of 5° on two scored rows and 15° on the third: two of
// three outside, a mean bound of 25/3°.
TEST(QuatctlEval, UncertaintyCountsTheScoredRowsWithinTheirBounds) {
  TempDir dir;
  const std::string out = dir.write("out.csv",
                                    "t,qw,qx,qy,qz,incl95_deg,head95_deg\n"
                                    "0.000000,0.7071067811865476,0,0,0.7071067811865476,0,0\n"
                                    "0.010000,0.9961946980917455,0,0,0.08715574274765817,1,5\n"
                                    "0.020000,0.9961946980917455,0,0,0.08715574274765817,1,5\n"
                                    "0.030000,0.9961946980917455,0,0,0.08715574274765817,1,5\n"
                                    "0.040000,0.9961946980917455,0,0,0.08715574274765817,1,15\n");
  const auto r = quatctl({"eval", out, dir.write("truth.csv", kTruth), "--json", "--uncertainty"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["heading_within95"].get<double>(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(j["head95_mean_deg"].get<double>(), 25.0 / 3.0, 1e-9);
  EXPECT_NEAR(j["inclination_within95"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(j["incl95_mean_deg"].get<double>(), 1.0, 1e-9);
}

TEST(QuatctlEval, UncertaintyWithoutBoundColumnsNamesThem) {
  TempDir dir;
  const auto r = quatctl(
      {"eval", dir.write("out.csv", kHeading10), dir.write("truth.csv", kTruth), "--uncertainty"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("incl95_deg,head95_deg"));
}

TEST(QuatctlEval, ABoundThatIsNotANumberNamesTheLineAndColumn) {
  TempDir dir;
  const std::string out = dir.write("out.csv",
                                    "t,qw,qx,qy,qz,incl95_deg,head95_deg\n"
                                    "0.000000,1,0,0,0,0,0\n"
                                    "0.010000,1,0,0,0,x,0\n");
  const auto r = quatctl({"eval", out, dir.write("truth.csv", kTruth), "--uncertainty"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("out.csv:3: column 6"));
}

TEST(QuatctlEval, ScoresEveryRowWithTruthWhenThereIsNoMovementColumn) {
  TempDir dir;
  const std::string truth =
      "t,qw,qx,qy,qz\n0.000000,1,0,0,0\n0.010000,1,0,0,0\n0.020000,1,0,0,0\n"
      "0.030000,1,0,0,0\n0.040000,1,0,0,0\n";
  const auto r =
      quatctl({"eval", dir.write("out.csv", kHeading10), dir.write("truth.csv", truth), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scored"], 5);
  // RMS of one 90° and four 10° errors.
  EXPECT_NEAR(j["heading_deg"].get<double>(), std::sqrt((90.0 * 90.0 + 4 * 100.0) / 5.0), 1e-9);
}

TEST(QuatctlEval, PrintsATableByDefault) {
  TempDir dir;
  const auto r =
      quatctl({"eval", dir.write("out.csv", kHeading10), dir.write("truth.csv", kTruth)});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("heading"));
  EXPECT_THAT(r.out, HasSubstr("10.000"));
  EXPECT_THAT(r.out, HasSubstr("inclination"));
}

TEST(QuatctlEval, NamesTheLineWhereTimesDisagree) {
  TempDir dir;
  std::string out = kHeading10;
  out.replace(out.find("0.030000"), 8, "0.031000");
  const auto r = quatctl({"eval", dir.write("out.csv", out), dir.write("truth.csv", kTruth)});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("out.csv:5"));
  EXPECT_THAT(r.err, HasSubstr("does not match t = 0.03 on line 6"));
}

TEST(QuatctlEval, RejectsFilesOfDifferentLength) {
  TempDir dir;
  std::string out = kHeading10;
  out.erase(out.rfind("0.040000"));
  const auto r = quatctl({"eval", dir.write("out.csv", out), dir.write("truth.csv", kTruth)});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("more rows than the output"));
}

TEST(QuatctlEval, RejectsATruthLogWithoutTruthColumns) {
  TempDir dir;
  const auto r = quatctl({"eval", dir.write("out.csv", kHeading10),
                          dir.write("truth.csv", "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("no 'qw' column"));
}

}  // namespace
}  // namespace quatd::testing
