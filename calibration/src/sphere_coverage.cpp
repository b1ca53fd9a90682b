// SPDX-License-Identifier: MIT
// Fibonacci lattice: N points with z evenly spaced in (−1, 1) (equal-area bands, Archimedes)
// and longitudes advancing by the golden angle, so each point's Voronoi cell has about the
// same area 4π/N.
#include "quatd/calibration/sphere_coverage.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Dense>

namespace quatd::calibration {

SphereCoverage::SphereCoverage(std::size_t cells) {
  if (cells < 12) throw std::invalid_argument("SphereCoverage: at least 12 cells");
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  const double n = static_cast<double>(cells);
  for (std::size_t i = 0; i < cells; ++i) {
    const double z = 1.0 - (2.0 * static_cast<double>(i) + 1.0) / n;
    const double r = std::sqrt(1.0 - z * z);
    const double lon = golden * static_cast<double>(i);
    centers_.push_back({r * std::cos(lon), r * std::sin(lon), z});
  }
  counts_.assign(cells, 0);
}

std::size_t SphereCoverage::cell(const fusion::Vec3& v) const noexcept {
  std::size_t best = 0;
  double best_dot = -2.0;
  for (std::size_t i = 0; i < centers_.size(); ++i) {
    const double d = fusion::dot(v, centers_[i]);
    if (d > best_dot) {
      best_dot = d;
      best = i;
    }
  }
  return best;
}

void SphereCoverage::add(const fusion::Vec3& v) noexcept {
  const double len = fusion::norm(v);
  if (!(len > 0.0) || !std::isfinite(len)) return;
  ++counts_[cell(v)];
}

std::size_t SphereCoverage::occupied() const noexcept {
  return static_cast<std::size_t>(
      std::count_if(counts_.begin(), counts_.end(), [](std::size_t c) { return c > 0; }));
}

double SphereCoverage::fraction() const noexcept {
  return static_cast<double>(occupied()) / static_cast<double>(counts_.size());
}

namespace {

struct Moments {
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  std::size_t n = 0;
};

Moments moments(const std::vector<fusion::Vec3>& centers, const std::vector<std::size_t>& counts) {
  Moments m;
  for (std::size_t i = 0; i < centers.size(); ++i) {
    if (!counts[i]) continue;
    const Eigen::Vector3d u(centers[i].x, centers[i].y, centers[i].z);
    m.second += u * u.transpose();
    m.first += u;
    ++m.n;
  }
  if (m.n) {
    m.second /= static_cast<double>(m.n);
    m.first /= static_cast<double>(m.n);
  }
  return m;
}

}  // namespace

double SphereCoverage::spread() const noexcept {
  const Moments m = moments(centers_, counts_);
  if (!m.n) return 0.0;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m.second);
  return 3.0 * std::max(0.0, es.eigenvalues()(0));
}

double SphereCoverage::imbalance() const noexcept {
  return moments(centers_, counts_).first.norm();
}

fusion::Vec3 SphereCoverage::missing_direction() const noexcept {
  const Moments m = moments(centers_, counts_);
  if (!m.n) return {0, 0, 1};
  if (m.first.norm() > 0.5) {
    const Eigen::Vector3d d = -m.first.normalized();
    return {d(0), d(1), d(2)};
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m.second);
  const Eigen::Vector3d d = es.eigenvectors().col(0);
  return {d(0), d(1), d(2)};
}

std::string SphereCoverage::missing_axis() const {
  const fusion::Vec3 d = missing_direction();
  const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
  if (ax >= ay && ax >= az) return d.x >= 0 ? "+x" : "-x";
  if (ay >= az) return d.y >= 0 ? "+y" : "-y";
  return d.z >= 0 ? "+z" : "-z";
}

std::string SphereCoverage::bar(std::size_t width) const {
  const auto filled =
      static_cast<std::size_t>(std::lround(fraction() * static_cast<double>(width)));
  return fmt::format("[{}{}] {:3.0f} %", std::string(filled, '#'), std::string(width - filled, '.'),
                     100.0 * fraction());
}

}  // namespace quatd::calibration
