// SPDX-License-Identifier: MIT
// quatctl allan through the real binary: the Kalibr file and the plot from a simulated still
// log of known noise, and the refusals (a moving sensor, gaps, too short a record).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "temp_file.hpp"

namespace quatd::testing {
namespace {

using ::testing::HasSubstr;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The `key: value` lines of a flat YAML file, comments stripped.
std::map<std::string, double> yaml_numbers(const std::string& text) {
  std::map<std::string, double> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    line = line.substr(0, line.find('#'));
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    try {
      out[line.substr(0, colon)] = std::stod(line.substr(colon + 1));
    } catch (const std::exception&) {
    }
  }
  return out;
}

std::string simulate_still(const TempDir& dir, const std::string& name, double duration_s,
                           const std::vector<std::string>& extra = {}) {
  const std::string out = dir.file(name);
  std::vector<std::string> args{"simulate",
                                "--motion",
                                "static",
                                "--duration",
                                std::to_string(duration_s),
                                "--rate",
                                "50",
                                "--noise",
                                "none",
                                "--no-mag",
                                "--set",
                                "gyro_noise_density=2e-4",
                                "--set",
                                "accel_noise_density=3e-3",
                                "-q",
                                "-o",
                                out};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto r = quatctl(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return out;
}

TEST(QuatctlAllan, WritesTheKalibrNoiseModelAndAPlotOfAStillLog) {
  TempDir dir;
  const std::string log = simulate_still(dir, "still.csv", 600);
  const std::string yaml = dir.file("imu.yaml");
  const std::string svg = dir.file("allan.svg");
  const auto r = quatctl({"allan", log, "--kalibr", yaml, "--plot", svg});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("noise density"));
  EXPECT_THAT(r.out, HasSubstr("hint:"));  // ten minutes: too short for the random walk
  const auto k = yaml_numbers(slurp(yaml));
  ASSERT_EQ(k.count("gyroscope_noise_density"), 1u) << slurp(yaml);
  EXPECT_NEAR(k.at("gyroscope_noise_density"), 2e-4, 0.1 * 2e-4);
  EXPECT_NEAR(k.at("accelerometer_noise_density"), 3e-3, 0.1 * 3e-3);
  EXPECT_EQ(k.count("gyroscope_random_walk"), 1u);
  EXPECT_EQ(k.count("accelerometer_random_walk"), 1u);
  EXPECT_DOUBLE_EQ(k.at("update_rate"), 50.0);
  const std::string plot = slurp(svg);
  EXPECT_THAT(plot, HasSubstr("<svg"));
  EXPECT_GE(std::count(plot.begin(), plot.end(), '\n'), 20);

  const auto j = quatctl({"allan", log, "--json"});
  ASSERT_EQ(j.exit_code, 0) << j.err;
  const auto doc = nlohmann::json::parse(j.out);
  EXPECT_EQ(doc["samples"], 30000);
  EXPECT_NEAR(doc["gyro"]["z"]["noise_density"].get<double>(), 2e-4, 0.1 * 2e-4);
  EXPECT_GT(doc["accel"]["x"]["curve"].size(), 30u);
}

TEST(QuatctlAllan, RefusesAMovingSensorWithTheReason) {
  TempDir dir;
  const std::string out = dir.file("sine.csv");
  ASSERT_EQ(quatctl({"simulate", "--duration", "60", "-q", "-o", out}).exit_code, 0);
  const auto r = quatctl({"allan", out});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("the sensor moved"));
}

TEST(QuatctlAllan, RefusesGapsAndTooShortARecord) {
  TempDir dir;
  const std::string gappy =
      simulate_still(dir, "gappy.csv", 120, {"--set", "drop_probability=0.01"});
  const auto r = quatctl({"allan", gappy});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("gaps"));

  const std::string tiny = simulate_still(dir, "tiny.csv", 1);
  const auto t = quatctl({"allan", tiny});
  EXPECT_EQ(t.exit_code, 2);
  EXPECT_THAT(t.err, HasSubstr("samples"));
  EXPECT_EQ(quatctl({"allan", dir.file("missing.csv")}).exit_code, 2);
}

}  // namespace
}  // namespace quatd::testing
