// SPDX-License-Identifier: MIT
// Allan deviation of one sensor axis and the noise terms read from it (docs/noise.md): white
// noise (angle / velocity random walk), bias instability and rate random walk, the quantities
// an estimator such as Kalibr or VINS takes as its IMU noise model.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace quatd::quatctl {

/// One point of an Allan deviation curve.
struct AllanPoint {
  double tau_s = 0.0;        ///< averaging time τ = m · τ₀, s
  double adev = 0.0;         ///< overlapping Allan deviation at τ, the sample's unit
  double independent = 0.0;  ///< N / m: how many independent clusters the record holds at τ
};

/// The overlapping Allan deviation of `x` (samples every `tau0_s` seconds) at cluster sizes
/// m = 1 … (N − 1) / 2, spaced about `points_per_decade` per decade. Empty when N < 3.
/// Throws std::invalid_argument for tau0_s ≤ 0 or points_per_decade < 1.
std::vector<AllanPoint> allan_deviation(std::span<const double> x, double tau0_s,
                                        int points_per_decade = 10);

/// The noise model σ²(τ) = N²/τ + (2 ln 2 / π) B² + K² τ / 3 (IEEE Std 952 terms: white noise
/// N, bias instability B, rate random walk K), with every coefficient ≥ 0.
struct NoiseFit {
  double white = 0.0;             ///< N: noise density, unit/√Hz (= ARW or VRW, unit·√s)
  double bias_instability = 0.0;  ///< B, unit (the flat floor is 0.664 B)
  double random_walk = 0.0;       ///< K: bias random walk, unit/s/√Hz (= unit/√s)
  double tau_min_s = 0.0;         ///< where the measured curve is lowest, s
  double adev_min = 0.0;          ///< its value there, unit
  double tau_max_s = 0.0;         ///< the longest τ the fit used, s
};

/// The (2 ln 2 / π)^½ ≈ 0.664 factor between B and the flat floor of the deviation.
double bias_instability_floor_factor() noexcept;

/// Fits the model to the points with τ ≤ record / 10 (longer ones hold too few clusters to
/// trust), minimising the relative error of σ² weighted by each point's independent clusters,
/// over every subset of the three terms that keeps all coefficients ≥ 0.
NoiseFit fit_noise(std::span<const AllanPoint> curve);

/// The model's Allan deviation at τ.
double model_adev(const NoiseFit& fit, double tau_s) noexcept;

}  // namespace quatd::quatctl
