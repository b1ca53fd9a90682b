// SPDX-License-Identifier: MIT
// The gyro bias kept across restarts ([state] file): a small JSON file
// {"gyro_bias_rad_s":[x,y,z]} written atomically at stop (recording::OutputFile: a new
// temporary file beside it, synced, renamed over it, the directory synced).
#pragma once

#include <optional>
#include <string>

#include "quatd/fusion/vec3.hpp"

namespace quatd::daemon {

/// The saved bias, rad/s; nullopt when the file does not exist. Throws std::runtime_error
/// naming the file when it exists but is malformed.
std::optional<fusion::Vec3> load_gyro_bias(const std::string& path);
/// Throws std::system_error naming the file when it cannot be written (a full disk) or is not
/// a regular file; the file that was there is then left as it was.
void save_gyro_bias(const std::string& path, const fusion::Vec3& bias_rad_s);

}  // namespace quatd::daemon
