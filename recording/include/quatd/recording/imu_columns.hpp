// SPDX-License-Identifier: MIT
// ImuColumns / ImuRecord: the typed view of a log row (docs/log-format.md known columns).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "quatd/fusion/quaternion.hpp"
#include "quatd/fusion/vec3.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::recording {

/// One log row as typed values. Cells that were empty are nullopt.
struct ImuRecord {
  double t_s = 0.0;                         ///< s
  fusion::Vec3 gyro;                        ///< rad/s
  fusion::Vec3 accel;                       ///< m/s²
  std::optional<fusion::Vec3> mag;          ///< µT
  std::optional<fusion::Quaternion> truth;  ///< sensor → earth, from qw,qx,qy,qz
  std::optional<double> temp_c;             ///< °C
  std::optional<bool> movement;             ///< BROAD's scoring flag
  std::optional<double> speed_m_s;          ///< forward speed along sensor x, m/s
};

/// Where the known columns are in a header; found once, used for every row.
class ImuColumns {
 public:
  /// Throws FormatError (line 0) when a required column is missing or a group (mx,my,mz or
  /// qw..qz) is incomplete.
  ImuColumns(const Header& header, const std::string& file);

  [[nodiscard]] bool has_mag() const noexcept { return mag_.has_value(); }
  [[nodiscard]] bool has_truth() const noexcept { return truth_.has_value(); }
  [[nodiscard]] bool has_movement() const noexcept { return movement_.has_value(); }
  [[nodiscard]] bool has_speed() const noexcept { return speed_.has_value(); }

  /// Throws FormatError when gyro or accel cells are empty, or a group is partly empty.
  [[nodiscard]] ImuRecord record(const Row& row) const;

 private:
  std::string file_;
  std::size_t t_ = 0;
  std::array<std::size_t, 3> gyro_{};
  std::array<std::size_t, 3> accel_{};
  std::optional<std::array<std::size_t, 3>> mag_;
  std::optional<std::array<std::size_t, 4>> truth_;
  std::optional<std::size_t> temp_;
  std::optional<std::size_t> movement_;
  std::optional<std::size_t> speed_;
};

/// Seconds (as in files) to integer nanoseconds (as inside), rounded to nearest.
inline std::int64_t seconds_to_ns(double t_s) noexcept {
  return static_cast<std::int64_t>(t_s * 1e9 + (t_s >= 0 ? 0.5 : -0.5));
}
inline double ns_to_seconds(std::int64_t t_ns) noexcept {
  return static_cast<double>(t_ns) * 1e-9;
}

}  // namespace quatd::recording
