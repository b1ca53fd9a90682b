// SPDX-License-Identifier: MIT
// What the filter learned, kept across restarts ([state] file): a small JSON file
// {"gyro_bias_rad_s":[x,y,z]}, with the online magnetometer calibration beside it when it is
// on and has applied an estimate ("mag_calibration": its parameters and variances, and the
// file calibration it was learned on top of), written atomically at stop
// (recording::OutputFile: a new temporary file beside it, synced, renamed over it, the
// directory synced). docs/calibration.md, "Online calibration".
#pragma once

#include <optional>
#include <string>

#include "quatd/fusion/mag_calibrator.hpp"
#include "quatd/fusion/mat3.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::daemon {

/// The saved bias, rad/s; nullopt when the file does not exist. Throws std::runtime_error
/// naming the file when it exists but is malformed.
std::optional<fusion::Vec3> load_gyro_bias(const std::string& path);
/// Throws std::system_error naming the file when it cannot be written (a full disk) or is not
/// a regular file; the file that was there is then left as it was.
void save_gyro_bias(const std::string& path, const fusion::Vec3& bias_rad_s);

/// The online calibration as saved, and the file calibration's magnetometer part it was
/// learned on top of (it means nothing over another one).
struct SavedMagCalibration {
  fusion::MagCalSnapshot snapshot;
  fusion::Vec3 base_hard_iron;
  fusion::Mat3 base_soft_iron = fusion::Mat3::identity();
  friend bool operator==(const SavedMagCalibration&, const SavedMagCalibration&) = default;
};

/// The saved online calibration; nullopt when the file or its "mag_calibration" does not
/// exist. Throws std::runtime_error naming the file and the key when it is malformed or
/// implausible (non-finite, negative variances, a soft-iron term beyond ±0.5, a hard iron
/// beyond 1000 µT, a lag beyond 1 s).
std::optional<SavedMagCalibration> load_mag_calibration(const std::string& path);
/// Writes the bias and, when given, the online calibration; errors as save_gyro_bias.
void save_state(const std::string& path, const fusion::Vec3& bias_rad_s,
                const std::optional<SavedMagCalibration>& mag);

}  // namespace quatd::daemon
