// SPDX-License-Identifier: MIT
// The accelerometer and the magnetometer are fitted the same way: each usable slice gives one
// point (its derotated mean), weighted by the inverse of its spread about that mean plus a
// floor (a slice that shakes or whose field wanders counts less), and the points must cover
// enough directions. Rests all in one orientation (a log with breaks) thus still leave the fit
// to the slow motion in between.
#include "quatd/calibration/calibrate.hpp"

#include <cmath>
#include <numbers>
#include <optional>

#include <fmt/format.h>

#include "quatd/calibration/ellipsoid_fit.hpp"
#include "quatd/calibration/sphere_coverage.hpp"

namespace quatd::calibration {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

struct Points {
  std::vector<fusion::Vec3> x;
  std::vector<double> w;
  std::vector<std::size_t> block;  // the slice each point came from
};

// A plain flag rather than std::optional: g++ 12 reports a false -Wmaybe-uninitialized for
// an optional of this size.
struct SphereFit {
  bool ok = false;
  EllipsoidFit fit;
  double coverage = 0.0;
  std::string model;
  std::string missing;
};

fusion::Vec3 corrected(const EllipsoidFit& f, const fusion::Vec3& x) {
  return f.matrix * (x - f.center);
}

/// Fits and judges one sensor's points; on failure returns the problem text.
SphereFit fit_sphere(const Points& p, const Limits& lim, const char* what,
                     const char* motion_advice, bool balance, std::string& problem) {
  if (p.x.size() < lim.min_cells) {
    problem = fmt::format("{}: only {} usable slices of data; {}", what, p.x.size(), motion_advice);
    return {};
  }
  auto fit = fit_ellipsoid(p.x, p.w, EllipsoidShape::kDiagonal, true);
  if (!fit) {
    problem = fmt::format(
        "{}: the readings do not lie on an ellipsoid (too few directions, or "
        "a disturbance); {}",
        what, motion_advice);
    return {};
  }
  SphereCoverage cov;
  for (const auto& x : p.x)
    cov.add(corrected(*fit, x));
  // With `balance`, each visited direction cell gets the same total weight: a log that rests
  // for minutes in one orientation must not make that direction outweigh all the others, since
  // a real magnetometer's readings are never exactly an ellipsoid and the fit would bend
  // towards the crowded part. The accelerometer keeps its inverse-variance weights: there the
  // error is linear acceleration in the moving slices, and the rests are the precise points.
  std::vector<double> cell_weight(cov.cells(), 0.0);
  std::vector<std::size_t> cell_of(p.x.size());
  for (std::size_t k = 0; k < p.x.size(); ++k) {
    cell_of[k] = cov.cell(corrected(*fit, p.x[k]));
    cell_weight[cell_of[k]] += p.w[k];
  }
  std::vector<double> w = p.w;
  if (balance) {
    for (std::size_t k = 0; k < p.x.size(); ++k)
      w[k] = p.w[k] / cell_weight[cell_of[k]];
    if (auto balanced = fit_ellipsoid(p.x, w, EllipsoidShape::kDiagonal, true)) fit = balanced;
  }
  std::string model = "diagonal";
  if (cov.occupied() >= lim.symmetric_cells) {
    if (auto full = fit_ellipsoid(p.x, w, EllipsoidShape::kSymmetric, true)) {
      fit = full;
      model = "symmetric";
      cov = SphereCoverage();
      for (const auto& x : p.x)
        cov.add(corrected(*fit, x));
    }
  }
  if (cov.occupied() < lim.min_cells) {
    problem = fmt::format("{}: the data cover {} of {} directions (at least {} needed); {}", what,
                          cov.occupied(), cov.cells(), lim.min_cells, motion_advice);
    return {};
  }
  if (cov.spread() < lim.min_spread) {
    problem = fmt::format(
        "{}: every direction lies close to one plane (spread {:.2f}, at least {:.2f} needed); "
        "turn the sensor so that its {} axis points along the {} as well",
        what, cov.spread(), lim.min_spread, cov.missing_axis(),
        std::string_view(what) == "accelerometer" ? "vertical" : "field");
    return {};
  }
  return SphereFit{true, *fit, 100.0 * cov.fraction(), model, cov.missing_axis()};
}

double determinant_cbrt(const fusion::Mat3& m) {
  return std::cbrt(fusion::determinant(m));
}

}  // namespace

CalibrationResult calibrate(std::span<const CalSample> samples, const SensorSet& sensors,
                            const Limits& lim) {
  CalibrationResult r;
  r.quality.samples = samples.size();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& s = samples[i];
    if (!std::isfinite(s.t_s) || !fusion::is_finite(s.gyro) || !fusion::is_finite(s.accel) ||
        (s.mag && !fusion::is_finite(*s.mag))) {
      r.problems.push_back(fmt::format(
          "sample {} (t = {} s) has a non-finite value (NaN or infinity); remove or repair the "
          "bad rows and calibrate again",
          i + 1, s.t_s));
      return r;
    }
  }
  if (samples.size() < 10) {
    r.problems.push_back(fmt::format("only {} samples; record at least a minute", samples.size()));
    return r;
  }

  std::vector<Block> blocks = make_blocks(samples, lim.block_s);
  const auto rests = find_rests(blocks, rest_thresholds(blocks), lim.min_rest_s);
  r.quality.rests = rests.size();
  std::size_t rest_samples = 0;
  fusion::Vec3 gyro_sum;
  for (const Rest& rest : rests) {
    r.quality.rest_s += rest.duration_s;
    rest_samples += rest.samples;
    gyro_sum += rest.gyro_mean * static_cast<double>(rest.samples);
  }
  fusion::Vec3 gyro_bias;
  if (rest_samples) gyro_bias = gyro_sum / static_cast<double>(rest_samples);
  if (sensors.gyro) {
    if (rests.empty()) {
      r.problems.push_back(fmt::format(
          "gyro: no rests (no still period of {:.1f} s or longer); hold the sensor still for "
          "2-3 s at the start and between orientations",
          lim.min_rest_s));
    } else {
      r.gyro_bias = gyro_bias;
      r.fitted.gyro = true;
    }
  }

  derotate(blocks, samples, gyro_bias);
  const double max_turn = lim.max_turn_deg / kDeg;

  SphereFit accel;
  if (sensors.accel || sensors.mag) {
    Points p;
    // The floor keeps the quietest slices from outweighing the rest by orders of magnitude;
    // 0.02 m/s² is about the noise of a slice's mean on a consumer part.
    constexpr double kAccelFloor = 0.02;
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      const Block& b = blocks[i];
      if (b.count < 3 || b.turn_rad > max_turn || b.accel_resid > lim.max_accel_resid) continue;
      p.x.push_back(b.accel);
      p.w.push_back(1.0 / (b.accel_resid * b.accel_resid + kAccelFloor * kAccelFloor));
      p.block.push_back(i);
    }
    r.quality.accel_points = p.x.size();
    std::string problem;
    accel = fit_sphere(p, lim, "accelerometer",
                       rests.size() >= 2 ? "hold still in at least 6 orientations (each face up "
                                           "once), or turn the sensor slowly through all of them"
                                         : "turn the sensor slowly so that each face points up "
                                           "in turn, or hold still in at least 6 orientations",
                       false, problem);
    if (accel.ok) {
      r.quality.accel_coverage_pct = accel.coverage;
      r.quality.accel_residual_pct = 100.0 * accel.fit.rms_residual;
      r.quality.accel_model = accel.model;
      r.quality.accel_missing = accel.missing;
      if (r.quality.accel_residual_pct > lim.max_accel_residual_pct) {
        problem = fmt::format(
            "accelerometer: residual {:.2f} % of g (limit {:.1f} %): the sensor was shaken or "
            "accelerated; move it more slowly, or hold still in each orientation",
            r.quality.accel_residual_pct, lim.max_accel_residual_pct);
        accel.ok = false;
      }
    }
    if (sensors.accel) {
      if (accel.ok) {
        r.accel_offset = accel.fit.center;
        const fusion::Mat3& s = accel.fit.matrix;
        r.accel_matrix = fusion::Mat3::from_rows(
            s.row(0) * kStandardGravity, s.row(1) * kStandardGravity, s.row(2) * kStandardGravity);
        r.fitted.accel = true;
      } else {
        r.problems.push_back(problem);
      }
    }
  }

  if (sensors.mag) {
    Points p;
    constexpr double kMagFloor = 0.3;  // µT: a slice mean's noise on a consumer magnetometer
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      const Block& b = blocks[i];
      if (b.count < 3 || !b.mag || b.turn_rad > max_turn) continue;
      p.x.push_back(*b.mag);
      p.w.push_back(1.0 / (b.mag_resid * b.mag_resid + kMagFloor * kMagFloor));
      p.block.push_back(i);
    }
    for (const auto& s : samples)
      if (s.mag) ++r.quality.mag_samples;
    r.quality.mag_points = p.x.size();
    std::string problem;
    SphereFit mag;
    if (r.quality.mag_samples) {
      mag = fit_sphere(p, lim, "magnetometer",
                       "turn the sensor slowly through every orientation (about the vertical "
                       "axis as well as about horizontal axes)",
                       true, problem);
    } else {
      problem = "magnetometer: the log has no magnetometer readings";
    }
    if (mag.ok) {
      const double f = 1.0 / determinant_cbrt(mag.fit.matrix);
      r.quality.field_ut = f;
      r.quality.mag_coverage_pct = mag.coverage;
      r.quality.mag_missing = mag.missing;
      r.quality.mag_residual_pct = 100.0 * mag.fit.rms_residual;
      // The dip from slices where gravity is well known: angle(up, field) − 90°.
      if (accel.ok) {
        double sum = 0.0, sum2 = 0.0;
        std::size_t n = 0;
        for (std::size_t k = 0; k < p.block.size(); ++k) {
          const Block& b = blocks[p.block[k]];
          if (b.accel_resid > 0.2) continue;
          const double dip =
              fusion::angle_between(corrected(accel.fit, b.accel), corrected(mag.fit, *b.mag)) *
                  kDeg -
              90.0;
          sum += dip;
          sum2 += dip * dip;
          ++n;
        }
        if (n) {
          r.quality.dip_deg = sum / static_cast<double>(n);
          r.quality.dip_sd_deg = std::sqrt(
              std::max(0.0, sum2 / static_cast<double>(n) - r.quality.dip_deg * r.quality.dip_deg));
        }
      }
      if (r.quality.mag_residual_pct > lim.max_mag_residual_pct) {
        problem = fmt::format(
            "magnetometer: residual {:.2f} % of the field (limit {:.1f} %): the field was "
            "disturbed or changing; calibrate away from steel, magnets, motors and cables",
            r.quality.mag_residual_pct, lim.max_mag_residual_pct);
        mag.ok = false;
      } else if (r.quality.dip_sd_deg > lim.max_dip_sd_deg) {
        problem = fmt::format(
            "magnetometer: the angle between field and gravity varies by {:.1f}° (limit "
            "{:.1f}°): the field was disturbed; calibrate away from steel, magnets and motors",
            r.quality.dip_sd_deg, lim.max_dip_sd_deg);
        mag.ok = false;
      }
    }
    if (mag.ok) {
      const double f = r.quality.field_ut;
      const EllipsoidFit& fit = mag.fit;
      r.mag_hard_iron = fit.center;
      r.mag_soft_iron = fusion::Mat3::from_rows(fit.matrix.row(0) * f, fit.matrix.row(1) * f,
                                                fit.matrix.row(2) * f);
      r.fitted.mag = true;
    } else {
      r.problems.push_back(problem);
    }
  }
  return r;
}

}  // namespace quatd::calibration
