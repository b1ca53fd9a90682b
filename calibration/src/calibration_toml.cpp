// SPDX-License-Identifier: MIT
// Numbers are written with 17 significant digits ({:.17g}) so that the file reads back bit
// for bit.
#include "quatd/calibration/calibration_toml.hpp"

#include <utility>

#include <fmt/format.h>

namespace quatd::calibration {
namespace {

std::string vec(const fusion::Vec3& v) {
  return fmt::format("[{:.17g}, {:.17g}, {:.17g}]", v.x, v.y, v.z);
}

std::string mat(const fusion::Mat3& m) {
  return fmt::format(
      "[{:.17g}, {:.17g}, {:.17g},\n  {:.17g}, {:.17g}, {:.17g},\n  {:.17g}, "
      "{:.17g}, {:.17g}]",
      m.m[0][0], m.m[0][1], m.m[0][2], m.m[1][0], m.m[1][1], m.m[1][2], m.m[2][0], m.m[2][1],
      m.m[2][2]);
}

}  // namespace

std::string toml_string(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7f) {
      out += fmt::format("\\u{:04X}", static_cast<unsigned>(u));
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string calibration_toml(const CalibrationResult& r, const std::string& source,
                             const std::string& date) {
  const Quality& q = r.quality;
  std::string t = fmt::format(
      "# Sensor calibration written by quatctl calibrate (docs/calibration.md).\n"
      "# quatd applies it with --calibration FILE or [calibration] file = \"FILE\".\n"
      "[calibration]\n");
  if (r.fitted.gyro) t += fmt::format("gyro_bias = {}  # rad/s\n", vec(r.gyro_bias));
  if (r.fitted.accel) {
    t += fmt::format("accel_offset = {}  # m/s²\n", vec(r.accel_offset));
    t += fmt::format("accel_matrix = {}\n", mat(r.accel_matrix));
  }
  if (r.fitted.mag) {
    t += fmt::format("mag_hard_iron = {}  # µT\n", vec(r.mag_hard_iron));
    t += fmt::format("mag_soft_iron = {}\n", mat(r.mag_soft_iron));
  }
  t += "\n[calibration.quality]\n";
  t += fmt::format("source = {}\n", toml_string(source));
  t += fmt::format("date = {}\n", toml_string(date));
  std::string fitted;
  for (const auto& [on, name] :
       {std::pair{r.fitted.gyro, "gyro"}, std::pair{r.fitted.accel, "accel"},
        std::pair{r.fitted.mag, "mag"}})
    if (on) fitted += fitted.empty() ? name : fmt::format(",{}", name);
  t += fmt::format("sensors = {}\n", toml_string(fitted));
  t += fmt::format("samples = {}\n", q.samples);
  t += fmt::format("rests = {}\nrest_s = {:.2f}\n", q.rests, q.rest_s);
  if (r.fitted.accel) {
    t += fmt::format(
        "accel_points = {}\naccel_coverage_pct = {:.1f}\naccel_residual_pct = {:.3f}\n"
        "accel_model = {}\n",
        q.accel_points, q.accel_coverage_pct, q.accel_residual_pct, toml_string(q.accel_model));
  }
  if (r.fitted.mag) {
    t += fmt::format(
        "mag_points = {}\nmag_coverage_pct = {:.1f}\nmag_residual_pct = {:.3f}\n"
        "field_ut = {:.2f}\n",
        q.mag_points, q.mag_coverage_pct, q.mag_residual_pct, q.field_ut);
    if (r.fitted.accel)
      t += fmt::format("dip_deg = {:.2f}\ndip_sd_deg = {:.2f}\n", q.dip_deg, q.dip_sd_deg);
  }
  return t;
}

}  // namespace quatd::calibration
