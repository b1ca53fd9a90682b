// SPDX-License-Identifier: MIT
// Reproducible random rotations and vectors for the maths tests.
#pragma once

#include <cmath>
#include <random>

#include "quatd/fusion/quaternion.hpp"

namespace quatd::fusion::testing {

class RandomRotations {
 public:
  explicit RandomRotations(unsigned seed = 12345) : rng_(seed) {}

  /// Uniform on SO(3): a normalised 4-D Gaussian, either sign of w.
  Quaternion rotation() {
    std::normal_distribution<double> n;
    return normalized(Quaternion{n(rng_), n(rng_), n(rng_), n(rng_)});
  }
  Vec3 vector(double scale = 1.0) {
    std::uniform_real_distribution<double> u(-scale, scale);
    return {u(rng_), u(rng_), u(rng_)};
  }
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }

 private:
  std::mt19937_64 rng_;
};

/// q and −q are the same rotation: compare up to sign.
inline double quaternion_distance(const Quaternion& a, const Quaternion& b) {
  const double plus = norm(a - b);
  const double minus = norm(a + b);
  return plus < minus ? plus : minus;
}

}  // namespace quatd::fusion::testing
