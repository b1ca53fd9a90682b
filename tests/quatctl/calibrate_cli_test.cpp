// SPDX-License-Identifier: MIT
// quatctl calibrate and quatctl fuse --calibration through the real binary, on a simulated
// uncalibrated sensor.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli.hpp"
#include "temp_file.hpp"

namespace quatd::testing {
namespace {

using ::testing::HasSubstr;

const std::vector<std::string> kUncalibrated = {
    "--set", "mag_bias=24,-17,31",
    "--set", "mag_matrix=1.1,0.05,-0.03,0.05,0.9,0.06,-0.03,0.06,1.04",
    "--set", "accel_bias=0.3,-0.22,0.27",
    "--set", "gyro_bias=0.012,-0.008,0.015"};

std::string simulate(const TempDir& dir, const std::string& name, std::vector<std::string> args) {
  const std::string out = dir.file(name);
  args.insert(args.begin(), {"simulate", "-q", "-o", out});
  args.insert(args.end(), kUncalibrated.begin(), kUncalibrated.end());
  const auto r = quatctl(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return out;
}

double total_error_deg(const std::string& fuse_stderr) {
  const auto at = fuse_stderr.find("total ");
  EXPECT_NE(at, std::string::npos) << fuse_stderr;
  return at == std::string::npos ? 1e9 : std::stod(fuse_stderr.substr(at + 6));
}

TEST(QuatctlCalibrate, FitWrittenAndAppliedByFuseBringsTheErrorDown) {
  TempDir dir;
  const auto log = simulate(dir, "cal.csv",
                            {"--motion", "random", "--duration", "150", "--set", "rms_dps=35",
                             "--set", "bandwidth_hz=0.3"});
  const std::string cal = dir.file("cal.toml");
  const auto c = quatctl({"calibrate", log, "-o", cal, "--sensors", "accel,mag", "--json"});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_THAT(c.out, HasSubstr("\"mag_hard_iron\""));
  EXPECT_THAT(c.err, HasSubstr("calibration written to"));
  const std::string text = read_file(cal);
  EXPECT_THAT(text, HasSubstr("[calibration]\n"));
  EXPECT_THAT(text, HasSubstr("mag_soft_iron = ["));
  EXPECT_THAT(text, HasSubstr("[calibration.quality]"));
  EXPECT_THAT(text, HasSubstr("mag_coverage_pct = "));
  EXPECT_THAT(text, ::testing::Not(HasSubstr("gyro_bias")));  // not asked for

  const auto test_log = simulate(dir, "test.csv", {"--motion", "sine", "--duration", "60"});
  const auto raw = quatctl({"fuse", test_log, "-o", dir.file("raw.csv")});
  const auto fixed = quatctl({"fuse", test_log, "-o", dir.file("fixed.csv"), "--calibration", cal});
  ASSERT_EQ(raw.exit_code, 0) << raw.err;
  ASSERT_EQ(fixed.exit_code, 0) << fixed.err;
  EXPECT_LT(total_error_deg(fixed.err), 0.5 * total_error_deg(raw.err)) << raw.err << "\n"
                                                                        << fixed.err;
}

TEST(QuatctlCalibrate, OneOrientationExitsOneWithAdviceAndWritesNothing) {
  TempDir dir;
  const auto log = simulate(dir, "still.csv", {"--motion", "static", "--duration", "20"});
  const std::string cal = dir.file("cal.toml");
  const auto r = quatctl({"calibrate", log, "-o", cal});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("cannot support a calibration"));
  EXPECT_THAT(r.err, HasSubstr("6 orientations"));
  EXPECT_FALSE(std::filesystem::exists(cal));
}

TEST(QuatctlCalibrate, BadUsageExitsTwo) {
  TempDir dir;
  const auto r =
      quatctl({"calibrate", kExcerpt, "-o", dir.file("c.toml"), "--sensors", "gyro,baro"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("'baro' is not gyro, accel or mag"));
  EXPECT_EQ(quatctl({"calibrate", kExcerpt}).exit_code, 2);
}

TEST(QuatctlFuse, BadCalibrationFileExitsTwoNamingTheKey) {
  TempDir dir;
  const auto cal =
      dir.write("bad.toml", "[calibration]\nmag_soft_iron = [1, 0.2, 0, 0, 1, 0, 0, 0, 1]\n");
  const auto r = quatctl({"fuse", kExcerpt, "-o", dir.file("o.csv"), "--calibration", cal});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("calibration.mag_soft_iron: matrix is not symmetric"));
  EXPECT_THAT(r.err, HasSubstr("bad.toml"));
}

}  // namespace
}  // namespace quatd::testing
