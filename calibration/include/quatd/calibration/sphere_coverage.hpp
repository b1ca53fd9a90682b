// SPDX-License-Identifier: MIT
// SphereCoverage: which directions a set of vectors has visited, on a near-equal-area partition
// of the sphere (the Voronoi cells of a Fibonacci lattice), and which sensor axis the missing
// directions lie around.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "quatd/fusion/vec3.hpp"

namespace quatd::calibration {

class SphereCoverage {
 public:
  /// `cells` ≥ 12; 100 makes one cell about 11.5° across.
  explicit SphereCoverage(std::size_t cells = 100);

  /// The index of the cell `v` points into (v non-zero).
  [[nodiscard]] std::size_t cell(const fusion::Vec3& v) const noexcept;
  /// Counts the direction of `v` (a zero vector is ignored).
  void add(const fusion::Vec3& v) noexcept;
  [[nodiscard]] std::size_t cells() const noexcept { return centers_.size(); }
  [[nodiscard]] std::size_t occupied() const noexcept;
  /// occupied / cells, in [0, 1].
  [[nodiscard]] double fraction() const noexcept;
  /// The smallest eigenvalue of the mean of u uᵀ over the occupied cells' centres, times 3:
  /// 1 for an even spread (e.g. the six faces), 0 when every direction lies in one plane.
  [[nodiscard]] double spread() const noexcept;
  /// |mean of the occupied centres|: 0 when opposite directions balance, 1 for one direction.
  [[nodiscard]] double imbalance() const noexcept;
  /// The unit direction least visited: the eigenvector of `spread()` (a plane's normal), or the
  /// opposite of the mean when the directions are lopsided.
  [[nodiscard]] fusion::Vec3 missing_direction() const noexcept;
  /// "+x", "-z", … : the sensor axis closest to missing_direction().
  [[nodiscard]] std::string missing_axis() const;
  /// A text bar "[#####.....] 52 %" of `width` characters.
  [[nodiscard]] std::string bar(std::size_t width) const;

 private:
  std::vector<fusion::Vec3> centers_;
  std::vector<std::size_t> counts_;
};

}  // namespace quatd::calibration
