// SPDX-License-Identifier: MIT
#include "quatd/calibration/blocks.hpp"

#include <algorithm>
#include <cmath>

#include "quatd/fusion/quaternion.hpp"

namespace quatd::calibration {
namespace {

double median_dt(std::span<const CalSample> s) {
  std::vector<double> dt;
  for (std::size_t i = 1; i < s.size(); ++i)
    dt.push_back(s[i].t_s - s[i - 1].t_s);
  if (dt.empty()) return 0.0;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

std::vector<Block> make_blocks(std::span<const CalSample> samples, double block_s) {
  std::vector<Block> out;
  const double gap_s = std::max(5.0 * median_dt(samples), 1e-6);
  std::size_t i = 0;
  while (i < samples.size()) {
    Block b;
    b.first = i;
    b.t0_s = samples[i].t_s;
    std::size_t j = i + 1;
    while (j < samples.size() && samples[j].t_s - b.t0_s < block_s &&
           samples[j].t_s - samples[j - 1].t_s <= gap_s)
      ++j;
    b.count = j - i;
    b.t1_s = samples[j - 1].t_s;
    for (std::size_t k = i; k < j; ++k) {
      b.gyro_mean += samples[k].gyro;
      b.accel_mean += samples[k].accel;
    }
    const double n = static_cast<double>(b.count);
    b.gyro_mean = b.gyro_mean / n;
    b.accel_mean = b.accel_mean / n;
    for (std::size_t k = i; k < j; ++k) {
      b.gyro_dev += fusion::squared_norm(samples[k].gyro - b.gyro_mean);
      b.accel_dev += fusion::squared_norm(samples[k].accel - b.accel_mean);
    }
    b.gyro_dev = std::sqrt(b.gyro_dev / n);
    b.accel_dev = std::sqrt(b.accel_dev / n);
    out.push_back(b);
    i = j;
  }
  return out;
}

void derotate(std::vector<Block>& blocks, std::span<const CalSample> samples,
              const fusion::Vec3& gyro_bias) {
  std::vector<fusion::Quaternion> q;
  for (Block& b : blocks) {
    // q[k] turns vectors of sample k's frame into the middle sample's frame. The gyro sample at
    // k is the rate over (t_{k−1}, t_k].
    const std::size_t mid = b.count / 2;
    q.assign(b.count, fusion::Quaternion::identity());
    for (std::size_t k = mid + 1; k < b.count; ++k) {
      const auto& s = samples[b.first + k];
      const double dt = s.t_s - samples[b.first + k - 1].t_s;
      q[k] = fusion::integrate(q[k - 1], s.gyro - gyro_bias, dt);
    }
    for (std::size_t k = mid; k-- > 0;) {
      const auto& next = samples[b.first + k + 1];
      const double dt = next.t_s - samples[b.first + k].t_s;
      q[k] = fusion::integrate(q[k + 1], next.gyro - gyro_bias, -dt);
    }
    fusion::Vec3 a, m;
    std::size_t nm = 0;
    b.turn_rad = 0.0;
    for (std::size_t k = 0; k < b.count; ++k) {
      const auto& s = samples[b.first + k];
      a += fusion::rotate(q[k], s.accel);
      if (s.mag) {
        m += fusion::rotate(q[k], *s.mag);
        ++nm;
      }
      b.turn_rad = std::max(b.turn_rad, fusion::norm(fusion::to_rotation_vector(q[k])));
    }
    b.accel = a / static_cast<double>(b.count);
    b.mag.reset();
    if (nm) b.mag = m / static_cast<double>(nm);
    double ra = 0.0, rm = 0.0;
    for (std::size_t k = 0; k < b.count; ++k) {
      const auto& s = samples[b.first + k];
      ra += fusion::squared_norm(fusion::rotate(q[k], s.accel) - b.accel);
      if (s.mag) rm += fusion::squared_norm(fusion::rotate(q[k], *s.mag) - *b.mag);
    }
    b.accel_resid = std::sqrt(ra / static_cast<double>(b.count));
    b.mag_resid = nm ? std::sqrt(rm / static_cast<double>(nm)) : 0.0;
  }
}

RestThresholds rest_thresholds(const std::vector<Block>& blocks) {
  std::vector<double> g, a;
  for (const Block& b : blocks) {
    if (b.count < 3) continue;
    g.push_back(b.gyro_dev);
    a.push_back(b.accel_dev);
  }
  // Bounds: a rest may not shake by more than ~1.7 °/s or 0.3 m/s² (a hand holding a sensor
  // still stays well below), and needs no finer threshold than a good MEMS part's noise.
  return {std::clamp(3.0 * percentile(g, 0.1), 0.003, 0.03),
          std::clamp(3.0 * percentile(a, 0.1), 0.02, 0.3)};
}

std::vector<Rest> find_rests(std::vector<Block>& blocks, const RestThresholds& th,
                             double min_rest_s) {
  // A rest turns at most at the gyro bias (an uncalibrated part: a few °/s) and its
  // accelerometer mean drifts by less than 0.1 m/s² (≈ 0.6° of tilt).
  constexpr double kMaxRestRate = 0.1;    // rad/s
  constexpr double kMaxAccelDrift = 0.1;  // m/s²
  for (Block& b : blocks)
    b.still = b.count >= 3 && b.gyro_dev < th.gyro_dev && b.accel_dev < th.accel_dev &&
              fusion::norm(b.gyro_mean) < kMaxRestRate;
  std::vector<Rest> rests;
  std::size_t i = 0;
  while (i < blocks.size()) {
    if (!blocks[i].still) {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    while (j < blocks.size() && blocks[j].still && blocks[j].t0_s - blocks[j - 1].t1_s < 0.1 &&
           fusion::norm(blocks[j].accel_mean - blocks[i].accel_mean) < kMaxAccelDrift &&
           fusion::norm(blocks[j].gyro_mean - blocks[i].gyro_mean) < th.gyro_dev)
      ++j;
    Rest r;
    r.first_block = i;
    r.blocks = j - i;
    r.duration_s = blocks[j - 1].t1_s - blocks[i].t0_s;
    for (std::size_t k = i; k < j; ++k) {
      const double n = static_cast<double>(blocks[k].count);
      r.gyro_mean += blocks[k].gyro_mean * n;
      r.accel_mean += blocks[k].accel_mean * n;
      r.samples += blocks[k].count;
    }
    r.gyro_mean = r.gyro_mean / static_cast<double>(r.samples);
    r.accel_mean = r.accel_mean / static_cast<double>(r.samples);
    if (r.duration_s >= min_rest_s) {
      rests.push_back(r);
    } else {
      for (std::size_t k = i; k < j; ++k)
        blocks[k].still = false;
    }
    i = j;
  }
  return rests;
}

}  // namespace quatd::calibration
