// SPDX-License-Identifier: MIT
#include "quatd/daemon/bias_store.hpp"

#include <sys/stat.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "quatd/recording/output_file.hpp"

namespace quatd::daemon {

namespace {

// The file's JSON; nullopt when it does not exist.
std::optional<nlohmann::json> read_state(const std::string& path) {
  // A FIFO there would hold the start in open(); nothing but a regular file is read.
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw std::runtime_error(path + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (errno == ENOENT) return std::nullopt;
    throw std::system_error(errno, std::generic_category(), "reading " + path);
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return nlohmann::json::parse(ss.str(), nullptr, false);
}

// N finite numbers from j[key], or a message naming the file and the key.
template <std::size_t N>
std::array<double, N> numbers(const nlohmann::json& j, const char* key, const std::string& path) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != N)
    throw std::runtime_error(
        fmt::format("{}: mag_calibration.{} must be {} numbers", path, key, N));
  std::array<double, N> v{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!j[key][i].is_number() || !std::isfinite(j[key][i].get<double>()))
      throw std::runtime_error(
          fmt::format("{}: mag_calibration.{} must hold finite numbers", path, key));
    v[i] = j[key][i].get<double>();
  }
  return v;
}

}  // namespace

std::optional<fusion::Vec3> load_gyro_bias(const std::string& path) {
  const auto state = read_state(path);
  if (!state) return std::nullopt;
  const nlohmann::json& j = *state;
  const char* key = "gyro_bias_rad_s";
  if (j.is_discarded() || !j.is_object() || !j.contains(key) || !j[key].is_array() ||
      j[key].size() != 3)
    throw std::runtime_error(fmt::format("{}: expected {{\"{}\":[x,y,z]}}", path, key));
  fusion::Vec3 b;
  double* v[3] = {&b.x, &b.y, &b.z};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!j[key][i].is_number())
      throw std::runtime_error(fmt::format("{}: {} must hold numbers", path, key));
    *v[i] = j[key][i].get<double>();
  }
  if (!fusion::is_finite(b) || fusion::norm(b) > 1.0)
    throw std::runtime_error(fmt::format("{}: implausible bias (|b| > 1 rad/s)", path));
  return b;
}

std::optional<SavedMagCalibration> load_mag_calibration(const std::string& path) {
  const auto state = read_state(path);
  if (!state || state->is_discarded() || !state->is_object() || !state->contains("mag_calibration"))
    return std::nullopt;
  const nlohmann::json& j = (*state)["mag_calibration"];
  if (!j.is_object()) throw std::runtime_error(path + ": mag_calibration must be an object");
  SavedMagCalibration m;
  m.snapshot.params = numbers<fusion::kMagCalParams>(j, "params", path);
  const auto var = numbers<2>(j, "variances", path);
  m.snapshot.offset_var = var[0];
  m.snapshot.lag_var = var[1];
  const auto b = numbers<3>(j, "base_hard_iron_uT", path);
  m.base_hard_iron = {b[0], b[1], b[2]};
  const auto t = numbers<9>(j, "base_soft_iron", path);
  m.base_soft_iron =
      fusion::Mat3::from_rows({t[0], t[1], t[2]}, {t[3], t[4], t[5]}, {t[6], t[7], t[8]});
  const auto& p = m.snapshot.params;
  for (std::size_t i = 0; i < 5; ++i)
    if (std::fabs(p[i]) > 0.5)
      throw std::runtime_error(path + ": mag_calibration.params: a soft-iron term beyond ±0.5");
  if (std::fabs(p[5]) > 1000.0 || std::fabs(p[6]) > 1000.0 || std::fabs(p[7]) > 1000.0)
    throw std::runtime_error(path + ": mag_calibration.params: a hard iron beyond 1000 µT");
  if (std::fabs(p[8]) > 1.0)
    throw std::runtime_error(path + ": mag_calibration.params: a lag beyond 1 s");
  if (var[0] < 0.0 || var[1] < 0.0)
    throw std::runtime_error(path + ": mag_calibration.variances must not be negative");
  return m;
}

void save_state(const std::string& path, const fusion::Vec3& b,
                const std::optional<SavedMagCalibration>& mag) {
  // Only a regular file (or nothing yet) is replaced; a FIFO or a device there would be
  // written directly and could hold the daemon at its stop.
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw std::system_error(EINVAL, std::generic_category(), path + ": not a regular file");
  nlohmann::json j{{"gyro_bias_rad_s", {b.x, b.y, b.z}}};
  if (mag) {
    const fusion::Mat3& t = mag->base_soft_iron;
    j["mag_calibration"] = {
        {"params", mag->snapshot.params},
        {"variances", {mag->snapshot.offset_var, mag->snapshot.lag_var}},
        {"base_hard_iron_uT",
         {mag->base_hard_iron.x, mag->base_hard_iron.y, mag->base_hard_iron.z}},
        {"base_soft_iron",
         {t(0, 0), t(0, 1), t(0, 2), t(1, 0), t(1, 1), t(1, 2), t(2, 0), t(2, 1), t(2, 2)}}};
  }
  recording::OutputFile out(path);
  out.write(j.dump() + "\n");
  out.commit();
}

void save_gyro_bias(const std::string& path, const fusion::Vec3& b) {
  save_state(path, b, std::nullopt);
}

}  // namespace quatd::daemon
