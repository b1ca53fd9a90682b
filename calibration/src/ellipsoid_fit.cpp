// SPDX-License-Identifier: MIT
// The fit works in normalised coordinates y = (x − mean) / spread so that the same tolerances
// serve µT, m/s² and unit data. The algebraic step solves the quadric
//   yᵀ M y + 2 nᵀ y = 1   (linear in M, n)
// whose centre is −M⁻¹n; it is biased by noise and by uneven coverage, so it only seeds the
// geometric refinement, which minimises Σ wₖ (|S(yₖ − c)| − 1)² over c and the independent
// entries of S (Levenberg–Marquardt with Marquardt's diagonal scaling).
#include "quatd/calibration/ellipsoid_fit.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>

namespace quatd::calibration {
namespace {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

Vector3d to_eigen(const fusion::Vec3& v) {
  return {v.x, v.y, v.z};
}

fusion::Mat3 to_mat3(const Matrix3d& m) {
  fusion::Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r.m[i][j] = m(i, j);
  return r;
}

/// The parameter vector: centre (3), then S's diagonal (3), then S01, S02, S12 (symmetric).
struct Params {
  Vector3d center;
  Matrix3d s;

  [[nodiscard]] VectorXd pack(EllipsoidShape shape) const {
    VectorXd p(shape == EllipsoidShape::kSymmetric ? 9 : 6);
    p << center, s(0, 0), s(1, 1), s(2, 2), VectorXd::Zero(p.size() - 6);
    if (shape == EllipsoidShape::kSymmetric) p.tail<3>() << s(0, 1), s(0, 2), s(1, 2);
    return p;
  }
  static Params unpack(const VectorXd& p) {
    Params r;
    r.center = p.head<3>();
    r.s = Matrix3d::Zero();
    r.s.diagonal() = p.segment<3>(3);
    if (p.size() == 9) {
      r.s(0, 1) = r.s(1, 0) = p(6);
      r.s(0, 2) = r.s(2, 0) = p(7);
      r.s(1, 2) = r.s(2, 1) = p(8);
    }
    return r;
  }
};

bool positive_definite(const Matrix3d& m) {
  Eigen::LLT<Matrix3d> llt(m);
  return llt.info() == Eigen::Success;
}

std::optional<Params> algebraic_fit(const std::vector<Vector3d>& y, const VectorXd& w,
                                    EllipsoidShape shape) {
  const bool full = shape == EllipsoidShape::kSymmetric;
  const Eigen::Index cols = full ? 9 : 6;
  MatrixXd a(static_cast<Eigen::Index>(y.size()), cols);
  VectorXd b(static_cast<Eigen::Index>(y.size()));
  for (std::size_t k = 0; k < y.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    const double sw = std::sqrt(w(i));
    const Vector3d& p = y[k];
    if (full) {
      a.row(i) << p(0) * p(0), p(1) * p(1), p(2) * p(2), 2 * p(0) * p(1), 2 * p(0) * p(2),
          2 * p(1) * p(2), 2 * p(0), 2 * p(1), 2 * p(2);
    } else {
      a.row(i) << p(0) * p(0), p(1) * p(1), p(2) * p(2), 2 * p(0), 2 * p(1), 2 * p(2);
    }
    a.row(i) *= sw;
    b(i) = sw;
  }
  Eigen::ColPivHouseholderQR<MatrixXd> qr(a);
  qr.setThreshold(1e-10);
  if (qr.rank() < cols) return std::nullopt;
  const VectorXd v = qr.solve(b);
  Matrix3d m = Matrix3d::Zero();
  m.diagonal() = v.head<3>();
  if (full) {
    m(0, 1) = m(1, 0) = v(3);
    m(0, 2) = m(2, 0) = v(4);
    m(1, 2) = m(2, 1) = v(5);
  }
  const Vector3d n = v.tail<3>();
  if (!positive_definite(m)) return std::nullopt;
  const Vector3d c = -m.ldlt().solve(n);
  const double k = 1.0 + c.dot(m * c);
  if (!(k > 0.0)) return std::nullopt;
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(m / k);
  if (es.eigenvalues().minCoeff() <= 0.0) return std::nullopt;
  return Params{c, es.operatorSqrt()};
}

/// Residuals √wₖ (|S(yₖ − c)| − 1) and, when `jac` is given, their Jacobian.
VectorXd residuals(const Params& p, const std::vector<Vector3d>& y, const VectorXd& w,
                   MatrixXd* jac, Eigen::Index n_params) {
  VectorXd r(static_cast<Eigen::Index>(y.size()));
  if (jac) jac->resize(r.size(), n_params);
  for (std::size_t k = 0; k < y.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    const Vector3d d = y[k] - p.center;
    const Vector3d v = p.s * d;
    const double len = v.norm();
    const double sw = std::sqrt(w(i));
    r(i) = sw * (len - 1.0);
    if (!jac) continue;
    const Vector3d u = len > 0.0 ? Vector3d(v / len) : Vector3d::Zero();
    // d|v|/dc = −Sᵀu; d|v|/dS_ii = u_i d_i; d|v|/dS_ij (i≠j, both entries) = u_i d_j + u_j d_i.
    jac->row(i).head<3>() = -(p.s.transpose() * u).transpose();
    for (int a = 0; a < 3; ++a)
      (*jac)(i, 3 + a) = u(a) * d(a);
    if (n_params == 9) {
      (*jac)(i, 6) = u(0) * d(1) + u(1) * d(0);
      (*jac)(i, 7) = u(0) * d(2) + u(2) * d(0);
      (*jac)(i, 8) = u(1) * d(2) + u(2) * d(1);
    }
    jac->row(i) *= sw;
  }
  return r;
}

unsigned refine(Params& p, const std::vector<Vector3d>& y, const VectorXd& w,
                EllipsoidShape shape) {
  VectorXd theta = p.pack(shape);
  const Eigen::Index n = theta.size();
  MatrixXd jac;
  VectorXd r = residuals(p, y, w, &jac, n);
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  unsigned steps = 0;
  for (int it = 0; it < 100; ++it) {
    const MatrixXd jtj = jac.transpose() * jac;
    const VectorXd g = jac.transpose() * r;
    bool improved = false;
    while (lambda < 1e12) {
      MatrixXd h = jtj;
      h.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-12);
      const VectorXd step = -h.ldlt().solve(g);
      const Params trial = Params::unpack(theta + step);
      if (positive_definite(trial.s)) {
        const VectorXd rt = residuals(trial, y, w, nullptr, n);
        const double ct = rt.squaredNorm();
        if (ct < cost) {
          theta += step;
          p = trial;
          const double drop = cost - ct;
          cost = ct;
          lambda = std::max(lambda / 10.0, 1e-12);
          improved = true;
          ++steps;
          if (drop <= 1e-14 * std::max(cost, 1e-300) || step.norm() < 1e-12) return steps;
          break;
        }
      }
      lambda *= 10.0;
    }
    if (!improved) break;
    r = residuals(p, y, w, &jac, n);
  }
  return steps;
}

}  // namespace

std::optional<EllipsoidFit> fit_ellipsoid(std::span<const fusion::Vec3> points,
                                          std::span<const double> weights, EllipsoidShape shape,
                                          bool robust) {
  const std::size_t min_points = shape == EllipsoidShape::kSymmetric ? 9 : 6;
  if (points.size() < min_points || (!weights.empty() && weights.size() != points.size()))
    return std::nullopt;
  VectorXd w0(static_cast<Eigen::Index>(points.size()));
  double wsum = 0.0;
  Vector3d mean = Vector3d::Zero();
  for (std::size_t k = 0; k < points.size(); ++k) {
    const double wk = weights.empty() ? 1.0 : weights[k];
    if (!(wk >= 0.0) || !std::isfinite(wk) || !fusion::is_finite(points[k])) return std::nullopt;
    w0(static_cast<Eigen::Index>(k)) = wk;
    wsum += wk;
    mean += wk * to_eigen(points[k]);
  }
  if (!(wsum > 0.0)) return std::nullopt;
  mean /= wsum;
  double spread = 0.0;
  for (std::size_t k = 0; k < points.size(); ++k)
    spread += w0(static_cast<Eigen::Index>(k)) * (to_eigen(points[k]) - mean).squaredNorm();
  spread = std::sqrt(spread / wsum);
  if (!(spread > 0.0)) return std::nullopt;
  std::vector<Vector3d> y;
  y.reserve(points.size());
  for (const auto& pt : points)
    y.emplace_back((to_eigen(pt) - mean) / spread);
  w0 /= wsum / static_cast<double>(points.size());

  auto p = algebraic_fit(y, w0, shape);
  if (!p) return std::nullopt;
  unsigned steps = refine(*p, y, w0, shape);
  if (robust) {
    for (int round = 0; round < 3; ++round) {
      const VectorXd r = residuals(*p, y, VectorXd::Ones(w0.size()), nullptr, 9);
      std::vector<double> a(static_cast<std::size_t>(r.size()));
      for (Eigen::Index i = 0; i < r.size(); ++i)
        a[static_cast<std::size_t>(i)] = std::abs(r(i));
      std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2), a.end());
      const double sigma = 1.4826 * a[a.size() / 2];
      if (!(sigma > 0.0)) break;
      VectorXd w = w0;
      for (Eigen::Index i = 0; i < r.size(); ++i)
        w(i) *= std::min(1.0, 2.5 * sigma / std::max(std::abs(r(i)), 1e-300));
      steps += refine(*p, y, w, shape);
    }
  }
  const VectorXd r = residuals(*p, y, w0, nullptr, 9);
  EllipsoidFit fit;
  fit.rms_residual = std::sqrt(r.squaredNorm() / static_cast<double>(r.size()));
  const Vector3d c = mean + spread * p->center;
  fit.center = {c(0), c(1), c(2)};
  fit.matrix = to_mat3(p->s / spread);
  fit.iterations = steps;
  return fit;
}

bool is_symmetric(const fusion::Mat3& m, double tolerance) noexcept {
  double scale = 0.0;
  for (const auto& row : m.m)
    for (double v : row)
      scale = std::max(scale, std::abs(v));
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (std::abs(m.m[i][j] - m.m[j][i]) > tolerance * scale) return false;
  return true;
}

bool is_positive_definite(const fusion::Mat3& m) noexcept {
  Matrix3d e;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      e(i, j) = 0.5 * (m.m[i][j] + m.m[j][i]);
  return positive_definite(e);
}

}  // namespace quatd::calibration
