// SPDX-License-Identifier: MIT
// The gyro bias kept across restarts ([state] file): a small JSON file
// {"gyro_bias_rad_s":[x,y,z]} written atomically (temporary file + rename) at stop.
#pragma once

#include <optional>
#include <string>

#include "quatd/fusion/vec3.hpp"

namespace quatd::daemon {

/// The saved bias, rad/s; nullopt when the file does not exist. Throws std::runtime_error
/// naming the file when it exists but is malformed.
std::optional<fusion::Vec3> load_gyro_bias(const std::string& path);
/// Throws std::system_error naming the file when it cannot be written.
void save_gyro_bias(const std::string& path, const fusion::Vec3& bias_rad_s);

}  // namespace quatd::daemon
