// SPDX-License-Identifier: MIT
// quatctl calibrate --socket PATH -o CAL.toml: the guided session. Raw samples come from the
// running daemon (watch format raw, binary encoding: exact times); every two seconds of data
// the whole fit runs again on everything so far and one progress line says what is covered,
// what is missing and how well the fit closes. It stops as soon as every requested sensor is
// fitted with enough coverage, at --timeout, or when the daemon ends its stream.
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "calibrate_live.hpp"
#include "commands.hpp"
#include "quatd/calibration/sphere_coverage.hpp"
#include "quatd/client/binary_frame.hpp"
#include "quatd/client/connection.hpp"

namespace quatd::quatctl {
namespace {

constexpr double kRefitEvery_s = 2.0;

std::string bar(double pct) {
  constexpr int kWidth = 20;
  const int filled = static_cast<int>(std::lround(pct / 100.0 * kWidth));
  return fmt::format("[{}{}] {:3.0f} %", std::string(static_cast<std::size_t>(filled), '#'),
                     std::string(static_cast<std::size_t>(kWidth - filled), '.'), pct);
}

/// One progress line: per sensor its coverage bar and residual, or why it is not there yet.
std::string progress(double t_s, const calibration::CalibrationResult& r,
                     const calibration::SensorSet& want) {
  const auto& q = r.quality;
  std::string line = fmt::format("{:5.0f} s  rests {}", t_s, q.rests);
  if (want.accel) {
    line += r.fitted.accel ? fmt::format("  accel {} {:.2f} %g", bar(q.accel_coverage_pct),
                                         q.accel_residual_pct)
                           : "  accel (not yet)";
    if (r.fitted.accel && q.accel_coverage_pct < kGoodCoverage_pct)
      line += fmt::format(" missing: {} up", q.accel_missing);
  }
  if (want.mag) {
    line += r.fitted.mag
                ? fmt::format("  mag {} {:.2f} %F", bar(q.mag_coverage_pct), q.mag_residual_pct)
                : "  mag (not yet)";
    if (r.fitted.mag && q.mag_coverage_pct < kGoodCoverage_pct)
      line += fmt::format(" missing: {} along the field", q.mag_missing);
  }
  return line;
}

}  // namespace

bool good_enough(const calibration::CalibrationResult& r, const calibration::SensorSet& want) {
  if (!r.problems.empty()) return false;
  if (want.accel && r.quality.accel_coverage_pct < kGoodCoverage_pct &&
      !(r.quality.accel_model == "diagonal" && r.quality.rests >= 6))
    return false;
  return !want.mag || r.quality.mag_coverage_pct >= kGoodCoverage_pct;
}

void run_live_calibration(const LiveOptions& o) {
  auto conn = connect_to_daemon(o.address);
  conn.request(watch_text({{"cmd", "watch"}, {"format", "raw"}, {"encoding", "binary"}}, o.address),
               "WATCH", kAnswerTimeoutMs);
  if (!o.quiet)
    fmt::print(stderr,
               "hold the sensor still for 3 s, then turn it slowly so that each face points up "
               "in turn, turning about the vertical at each (docs/calibration.md)\n");
  std::vector<calibration::CalSample> samples;
  calibration::CalibrationResult result;
  double next_fit_s = kRefitEvery_s;
  bool fitted_once = false;
  for (;;) {
    const client::Message m = conn.read(200);
    if (m.kind == client::Message::Kind::kClosed) break;
    if (m.kind != client::Message::Kind::kFrame) continue;
    const auto f =
        client::decode_frame({reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()});
    if (!f || f->format != client::FrameFormat::kRaw) continue;
    calibration::CalSample s;
    s.t_s = static_cast<double>(f->t_ns) * 1e-9;
    s.gyro = {f->values[0], f->values[1], f->values[2]};
    s.accel = {f->values[3], f->values[4], f->values[5]};
    if (!std::isnan(f->values[6])) s.mag = fusion::Vec3{f->values[6], f->values[7], f->values[8]};
    samples.push_back(s);
    const double t = s.t_s - samples.front().t_s;
    if (t >= next_fit_s) {
      next_fit_s = t + kRefitEvery_s;
      result = calibration::calibrate(samples, o.sensors);
      fitted_once = true;
      if (!o.quiet) fmt::print(stderr, "{}\n", progress(t, result, o.sensors));
      if (good_enough(result, o.sensors)) break;
    }
    if (t >= o.timeout_s) break;
  }
  // The last samples (a stream that ended) are part of the final fit.
  if (!fitted_once || !good_enough(result, o.sensors))
    result = calibration::calibrate(samples, o.sensors);
  finish_calibration(
      result, o.output,
      fmt::format("live: {}", o.address.tcp.empty() ? o.address.socket : o.address.tcp), o.json,
      o.quiet);
}

}  // namespace quatd::quatctl
