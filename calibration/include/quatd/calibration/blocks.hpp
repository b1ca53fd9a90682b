// SPDX-License-Identifier: MIT
// Blocks and rests: a log cut into short slices (a quarter of a second) with their statistics,
// and the runs of still slices that are rests. The gyro says how each sample's frame turned
// relative to its slice's middle, so a slice's mean accelerometer and magnetometer vectors
// are taken in one frame even while the sensor turns slowly ("derotated" means).
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "quatd/fusion/vec3.hpp"

namespace quatd::calibration {

/// One input sample, in the sensor's own (uncalibrated) units: rad/s, m/s², µT.
struct CalSample {
  double t_s = 0.0;
  fusion::Vec3 gyro;
  fusion::Vec3 accel;
  std::optional<fusion::Vec3> mag;
};

struct Block {
  std::size_t first = 0;  ///< index of its first sample
  std::size_t count = 0;
  double t0_s = 0.0, t1_s = 0.0;
  fusion::Vec3 gyro_mean;
  double gyro_dev = 0.0;  ///< RMS |gyro − gyro_mean|, rad/s
  fusion::Vec3 accel_mean;
  double accel_dev = 0.0;  ///< RMS |accel − accel_mean|, m/s²
  // Derotated (filled by derotate()):
  fusion::Vec3 accel;               ///< mean of the accelerometer turned into the middle's frame
  double accel_resid = 0.0;         ///< RMS of the turned samples about that mean, m/s²
  std::optional<fusion::Vec3> mag;  ///< likewise for the magnetometer, µT
  double mag_resid = 0.0;
  double turn_rad = 0.0;  ///< the largest turn from the middle within the slice
  bool still = false;
};

struct Rest {
  std::size_t first_block = 0, blocks = 0, samples = 0;
  double duration_s = 0.0;
  fusion::Vec3 gyro_mean;
  fusion::Vec3 accel_mean;
};

/// Cuts the samples into slices of about `block_s` (a gap in time starts a new slice).
std::vector<Block> make_blocks(std::span<const CalSample> samples, double block_s);
/// Fills each block's derotated means, integrating (gyro − gyro_bias) from its middle.
void derotate(std::vector<Block>& blocks, std::span<const CalSample> samples,
              const fusion::Vec3& gyro_bias);

struct RestThresholds {
  double gyro_dev = 0.0;   ///< rad/s
  double accel_dev = 0.0;  ///< m/s²
};
/// Stillness thresholds from the quietest slices (three times the 10th percentile of the
/// slices' deviations, kept within sensible absolute bounds so that a log without a rest
/// cannot call its slowest motion one).
RestThresholds rest_thresholds(const std::vector<Block>& blocks);
/// Marks still blocks and returns the rests: runs of still blocks at least `min_rest_s` long
/// whose mean gyro and accelerometer stay put (a slow steady turn is not a rest).
std::vector<Rest> find_rests(std::vector<Block>& blocks, const RestThresholds& th,
                             double min_rest_s);

}  // namespace quatd::calibration
