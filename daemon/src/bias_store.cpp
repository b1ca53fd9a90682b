// SPDX-License-Identifier: MIT
#include "quatd/daemon/bias_store.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace quatd::daemon {

std::optional<fusion::Vec3> load_gyro_bias(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (errno == ENOENT) return std::nullopt;
    throw std::system_error(errno, std::generic_category(), "reading " + path);
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  const auto j = nlohmann::json::parse(ss.str(), nullptr, false);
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

void save_gyro_bias(const std::string& path, const fusion::Vec3& b) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << nlohmann::json{{"gyro_bias_rad_s", {b.x, b.y, b.z}}}.dump() << "\n";
    out.flush();
    if (!out) throw std::system_error(errno, std::generic_category(), "writing " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::system_error(errno, std::generic_category(), "renaming " + tmp + " to " + path);
}

}  // namespace quatd::daemon
