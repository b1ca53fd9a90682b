// SPDX-License-Identifier: MIT
#include "quatd/daemon/bias_store.hpp"

#include <sys/stat.h>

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

std::optional<fusion::Vec3> load_gyro_bias(const std::string& path) {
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
  // Only a regular file (or nothing yet) is replaced; a FIFO or a device there would be
  // written directly and could hold the daemon at its stop.
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw std::system_error(EINVAL, std::generic_category(), path + ": not a regular file");
  recording::OutputFile out(path);
  out.write(nlohmann::json{{"gyro_bias_rad_s", {b.x, b.y, b.z}}}.dump() + "\n");
  out.commit();
}

}  // namespace quatd::daemon
