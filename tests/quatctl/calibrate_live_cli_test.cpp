// SPDX-License-Identifier: MIT
// The live calibration session end to end: a real quatd serving an uncalibrated simulated IMU
// (sim: with hard and soft iron and an accelerometer offset), quatctl calibrate --socket
// against it, and the file it writes applied by a second quatd whose STATUS shows it.
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../daemon/daemon_process.hpp"
#include "cli.hpp"

namespace quatd::testing {
namespace {

using ::testing::HasSubstr;

const std::string kUncalibratedSim =
    "sim:?motion=random&duration=150&rate=100&rms_dps=35&bandwidth_hz=0.3&seed=5&speed=0"
    "&mag_bias=24,-17,31&mag_matrix=1.1,0.05,-0.03,0.05,0.9,0.06,-0.03,0.06,1.04"
    "&accel_bias=0.3,-0.22,0.27";

std::vector<std::string> quatd_args(const std::string& socket, std::vector<std::string> extra) {
  // speed=0 with one awaited client and unbounded queues: every sample reaches the session.
  std::vector<std::string> a = {QUATD_PATH,
                                "--source",
                                kUncalibratedSim,
                                "--socket",
                                socket,
                                "--log-target",
                                "stderr",
                                "--wait-clients",
                                "1",
                                "--queue-records",
                                "0",
                                "--queue-bytes",
                                "200000000"};
  if (::geteuid() == 0) a.push_back("--allow-root");
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

TEST(QuatctlCalibrateLive, FitsFromTheDaemonsRawSamplesAndTheDaemonAppliesIt) {
  TempDir dir;
  const std::string socket = dir.file("q.sock");
  const std::string cal = dir.file("cal.toml");
  {
    ChildProcess daemon(quatd_args(socket, {}), {}, dir.file("quatd.log"));
    ASSERT_TRUE(wait_for_socket(socket, 10));
    const auto r = quatctl({"calibrate", "--socket", socket, "-o", cal, "--sensors", "accel,mag"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.err, HasSubstr("mag ["));  // at least one progress line
    EXPECT_THAT(r.err, HasSubstr("calibration written to"));
  }
  const std::string text = read_file(cal);
  EXPECT_THAT(text, HasSubstr("source = \"live: " + socket));
  EXPECT_THAT(text, HasSubstr("mag_hard_iron = [2"));  // ≈ 24 µT on x

  // A second daemon with --calibration: STATUS names the file and its quality.
  const std::string socket2 = dir.file("q2.sock");
  std::vector<std::string> args = quatd_args(socket2, {"--calibration", cal});
  ChildProcess daemon2(args, {}, dir.file("quatd2.log"));
  ASSERT_TRUE(wait_for_socket(socket2, 10));
  const auto s = quatctl({"status", "--socket", socket2, "--json"});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto j = nlohmann::json::parse(s.out);
  EXPECT_EQ(j["calibration"]["file"], cal);
  EXPECT_FALSE(j["calibration"]["identity"].get<bool>());
  EXPECT_GT(j["calibration"]["quality"]["mag_coverage_pct"].get<double>(), 50.0);
  const auto human = quatctl({"status", "--socket", socket2});
  EXPECT_THAT(human.out, HasSubstr("calib     " + cal));
}

TEST(QuatctlCalibrateLive, NoDaemonExitsOne) {
  TempDir dir;
  const auto r =
      quatctl({"calibrate", "--socket", dir.file("none.sock"), "-o", dir.file("c.toml")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("none.sock"));
}

}  // namespace
}  // namespace quatd::testing
