// SPDX-License-Identifier: MIT
// quatctl calibrate LOG -o CAL.toml [--sensors gyro,accel,mag] [--json]: fits a sensor
// calibration from a recorded log and writes it as a TOML file quatd reads
// (docs/calibration.md). Exit 1 with advice when the data cannot support the fit.

#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "calibrate_live.hpp"
#include "commands.hpp"
#include "quatd/calibration/calibrate.hpp"
#include "quatd/calibration/calibration_toml.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/output_file.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::quatctl {
namespace {

struct CalibrateOptions {
  std::string input;
  std::string output;
  std::string sensors = "gyro,accel,mag";
  DaemonAddress address;
  bool live = false;
  double timeout_s = 300.0;
  bool json = false;
  bool quiet = false;
};

calibration::SensorSet parse_sensors(const std::string& text) {
  calibration::SensorSet s{false, false, false};
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const auto comma = text.find(',', pos);
    const std::string name = text.substr(pos, comma == std::string::npos ? comma : comma - pos);
    if (name == "gyro") {
      s.gyro = true;
    } else if (name == "accel") {
      s.accel = true;
    } else if (name == "mag") {
      s.mag = true;
    } else {
      throw UsageError(fmt::format("--sensors '{}': '{}' is not gyro, accel or mag", text, name));
    }
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return s;
}

std::vector<calibration::CalSample> read_log(const std::string& path) {
  recording::Reader reader(path);
  const recording::ImuColumns cols(reader.header(), reader.path());
  std::vector<calibration::CalSample> out;
  while (const recording::Row* row = reader.next()) {
    const recording::ImuRecord r = cols.record(*row);
    out.push_back({r.t_s, r.gyro, r.accel, r.mag});
  }
  return out;
}

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

nlohmann::json calibration_json(const calibration::CalibrationResult& r) {
  const auto v = [](const fusion::Vec3& x) { return nlohmann::json::array({x.x, x.y, x.z}); };
  const auto m = [](const fusion::Mat3& a) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& row : a.m)
      for (double e : row)
        j.push_back(e);
    return j;
  };
  const auto& q = r.quality;
  nlohmann::json j;
  if (r.fitted.gyro) j["gyro_bias"] = v(r.gyro_bias);
  if (r.fitted.accel) {
    j["accel_offset"] = v(r.accel_offset);
    j["accel_matrix"] = m(r.accel_matrix);
  }
  if (r.fitted.mag) {
    j["mag_hard_iron"] = v(r.mag_hard_iron);
    j["mag_soft_iron"] = m(r.mag_soft_iron);
  }
  j["quality"] = {{"samples", q.samples},
                  {"rests", q.rests},
                  {"rest_s", q.rest_s},
                  {"accel_points", q.accel_points},
                  {"accel_coverage_pct", q.accel_coverage_pct},
                  {"accel_residual_pct", q.accel_residual_pct},
                  {"accel_model", q.accel_model},
                  {"mag_points", q.mag_points},
                  {"mag_coverage_pct", q.mag_coverage_pct},
                  {"mag_residual_pct", q.mag_residual_pct},
                  {"field_ut", q.field_ut},
                  {"dip_deg", q.dip_deg},
                  {"dip_sd_deg", q.dip_sd_deg}};
  j["problems"] = r.problems;
  return j;
}

void print_quality(const calibration::CalibrationResult& r) {
  const auto& q = r.quality;
  fmt::print(stderr, "samples {}, rests {} ({:.1f} s)\n", q.samples, q.rests, q.rest_s);
  if (r.fitted.gyro)
    fmt::print(stderr, "gyro bias [rad/s]: {:+.5f} {:+.5f} {:+.5f}\n", r.gyro_bias.x, r.gyro_bias.y,
               r.gyro_bias.z);
  if (r.fitted.accel)
    fmt::print(stderr,
               "accelerometer: offset [m/s²] {:+.4f} {:+.4f} {:+.4f}; {} slices, coverage "
               "{:.0f} %, residual {:.2f} % of g ({} matrix)\n",
               r.accel_offset.x, r.accel_offset.y, r.accel_offset.z, q.accel_points,
               q.accel_coverage_pct, q.accel_residual_pct, q.accel_model);
  if (r.fitted.mag)
    fmt::print(stderr,
               "magnetometer: hard iron [µT] {:+.2f} {:+.2f} {:+.2f}; {} slices, coverage "
               "{:.0f} %, residual {:.2f} % of the field; field {:.1f} µT, dip {:.1f}° "
               "(± {:.1f}°)\n",
               r.mag_hard_iron.x, r.mag_hard_iron.y, r.mag_hard_iron.z, q.mag_points,
               q.mag_coverage_pct, q.mag_residual_pct, q.field_ut, q.dip_deg, q.dip_sd_deg);
}

}  // namespace

void finish_calibration(const calibration::CalibrationResult& r, const std::string& output,
                        const std::string& source, bool json, bool quiet) {
  if (json) fmt::print("{}\n", calibration_json(r).dump(2));
  if (!quiet) print_quality(r);
  if (!r.problems.empty()) {
    std::string msg = "the data cannot support a calibration:";
    for (const auto& p : r.problems)
      msg += "\n  - " + p;
    throw std::runtime_error(msg);
  }
  // Complete or not at all: a SIGHUP never reads half a file, an old calibration survives a
  // failed write, and the log it came from is never overwritten.
  const std::string inputs[] = {source};
  recording::write_output_file(output, calibration::calibration_toml(r, source, utc_now()), inputs);
  if (!quiet) fmt::print(stderr, "calibration written to {}\n", output);
}

namespace {

void run_calibrate(const CalibrateOptions& o) {
  const calibration::SensorSet sensors = parse_sensors(o.sensors);
  if (o.live == !o.input.empty())
    throw UsageError("give a LOG, or --socket PATH (or --tcp) for a live session, not both");
  if (o.live) {
    run_live_calibration({o.address, o.output, sensors, o.timeout_s, o.json, o.quiet});
    return;
  }
  const auto samples = read_log(o.input);
  const auto result = calibration::calibrate(samples, sensors);
  finish_calibration(result, o.output, o.input, o.json, o.quiet);
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto opts = std::make_shared<CalibrateOptions>();
  auto* cmd = app.add_subcommand(
      "calibrate", "fit a gyro, accelerometer and magnetometer calibration from a log or live");
  cmd->add_option("input", opts->input, "input log (CSV, docs/log-format.md; '-' for stdin)");
  cmd->add_option("-o,--output", opts->output, "calibration file to write (TOML)")->required();
  cmd->add_option("--sensors", opts->sensors,
                  "comma-separated sensors to fit: gyro, accel, mag (default all three)");
  add_address_options(*cmd, opts->address);
  cmd->add_option("--timeout", opts->timeout_s,
                  "live session: stop after this many seconds of data (default 300)")
      ->check(CLI::Range(1.0, 86400.0));
  cmd->add_flag("--json", opts->json, "print the result as JSON on stdout");
  cmd->add_flag("-q,--quiet", opts->quiet, "print no summary");
  cmd->callback([opts, cmd] {
    // --socket has a default: only given on the command line does it select a live session.
    opts->live = cmd->count("--socket") > 0 || cmd->count("--tcp") > 0;
    run_calibrate(*opts);
  });
}

}  // namespace quatd::quatctl
