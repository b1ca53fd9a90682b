// SPDX-License-Identifier: MIT
// Gyro-aided magnetometer calibration (docs/calibration.md, "Online calibration").
//
// A calibrated field c = T m − d (T symmetric, d = T b) is fixed to the earth, so between two
// samples i and j it turns as the sensor did: c_i = R c_j, with R = R_i^T R_j from the gyro
// orientations. The residual r = T m_i − d − R (T m_j − d) is linear in (T, d), so every pair
// adds three rows to a least-squares problem kept in information form. The problem is
// homogeneous: α (T, d) fits as well as (T, d), and least squares would shrink α toward 0,
// where the residual vanishes whatever the data. T = I + E with trace E = 0 fixes α (the
// field's scale is of no use to the heading anyway).
#include "quatd/fusion/mag_calibrator.hpp"

#include <algorithm>
#include <cmath>

namespace quatd::fusion {
namespace {

constexpr int kN = kMagCalParams;
constexpr int kSoft = 5;  // the first kSoft parameters are E's

// Changes of the estimate below all of these are not applied: at a horizontal field of 14 µT
// (dip 71°, BROAD's lab) 0.25 µT of hard iron, 0.25 % of soft iron against the vertical field
// and 1 ms of lag at 3 rad/s are each a few tenths of a degree of heading, under the noise of
// the heading correction, while every change applied disturbs the reference the samples are
// judged against.
constexpr double kOffsetStepUt = 0.25;
constexpr double kSoftStep = 0.0025;
constexpr double kLagStepS = 0.001;

// Where row r of the packed upper triangle starts, so that packed() is one add in the loops.
constexpr std::array<int, kN> kRowStart = [] {
  std::array<int, kN> s{};
  for (int r = 0; r < kN; ++r)
    s[static_cast<std::size_t>(r)] = r * kN - r * (r - 1) / 2 - r;
  return s;
}();

constexpr int packed(int r, int c) noexcept {  // r <= c
  return kRowStart[static_cast<std::size_t>(r)] + c;
}
static_assert(packed(0, 0) == 0 && packed(0, kN - 1) == kN - 1 && packed(1, 1) == kN &&
              packed(kN - 1, kN - 1) == kN * (kN + 1) / 2 - 1);

// d(E m)/dθ_E for E = [[a, p, q], [p, b, s], [q, s, −a−b]], θ_E = (a, b, p, q, s).
using Cols = std::array<Vec3, kSoft>;
Cols soft_columns(const Vec3& m) noexcept {
  return {{{m.x, 0.0, -m.z}, {0.0, m.y, -m.z}, {m.y, m.x, 0.0}, {m.z, 0.0, m.x}, {0.0, m.z, m.y}}};
}

Mat3 soft_matrix(const std::array<double, kN>& t) noexcept {
  const double a = t[0], b = t[1], p = t[2], q = t[3], s = t[4];
  return Mat3::from_rows({1.0 + a, p, q}, {p, 1.0 + b, s}, {q, s, 1.0 - a - b});
}

// Solves the symmetric positive-definite system A x = y for the parameters first..kN−1 with
// the others held at x's values (a Cholesky factorisation; A packed upper). False when A is
// not positive definite (then x is left alone). `var` gets the diagonal of A⁻¹ for the
// parameters from var_first on (the rest are not needed, and cost most of the inverse).
bool solve(const std::array<double, kN*(kN + 1) / 2>& a, std::array<double, kN> y, int first,
           int var_first, std::array<double, kN>& x, std::array<double, kN>& var) noexcept {
  for (int r = first; r < kN; ++r)
    for (int c = 0; c < first; ++c)
      y[static_cast<std::size_t>(r)] -=
          a[static_cast<std::size_t>(packed(c, r))] * x[static_cast<std::size_t>(c)];
  const int n = kN - first;
  std::array<std::array<double, kN>, kN> l{};
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      double s = a[static_cast<std::size_t>(packed(first + j, first + i))];
      for (int k = 0; k < j; ++k)
        s -= l[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] *
             l[static_cast<std::size_t>(j)][static_cast<std::size_t>(k)];
      if (i == j) {
        if (!(s > 0.0)) return false;
        l[static_cast<std::size_t>(i)][static_cast<std::size_t>(i)] = std::sqrt(s);
      } else {
        l[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
            s / l[static_cast<std::size_t>(j)][static_cast<std::size_t>(j)];
      }
    }
  }
  // diag(A⁻¹) = diag(L⁻ᵀ L⁻¹): the squared column norms of L⁻¹ (L⁻¹ is lower triangular,
  // so column j needs only rows j.. of it).
  for (int j = std::max(var_first - first, 0); j < n; ++j) {
    std::array<double, kN> inv{};
    const auto uj = static_cast<std::size_t>(j);
    inv[uj] = 1.0 / l[uj][uj];
    double sum = inv[uj] * inv[uj];
    for (int i = j + 1; i < n; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      double s = 0.0;
      for (int k = j; k < i; ++k)
        s += l[ui][static_cast<std::size_t>(k)] * inv[static_cast<std::size_t>(k)];
      inv[ui] = -s / l[ui][ui];
      sum += inv[ui] * inv[ui];
    }
    var[static_cast<std::size_t>(first + j)] = sum;
  }
  std::array<double, kN> z{};
  for (int i = 0; i < n; ++i) {
    double s = y[static_cast<std::size_t>(first + i)];
    for (int k = 0; k < i; ++k)
      s -= l[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] *
           z[static_cast<std::size_t>(k)];
    z[static_cast<std::size_t>(i)] =
        s / l[static_cast<std::size_t>(i)][static_cast<std::size_t>(i)];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = z[static_cast<std::size_t>(i)];
    for (int k = i + 1; k < n; ++k)
      s -= l[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)] *
           x[static_cast<std::size_t>(first + k)];
    x[static_cast<std::size_t>(first + i)] =
        s / l[static_cast<std::size_t>(i)][static_cast<std::size_t>(i)];
  }
  return true;
}

}  // namespace

Vec3 MagCalibrator::hard_iron() const noexcept {
  // T is symmetric and near I, so its inverse exists; b = T⁻¹ d by Cramer's rule.
  const Mat3& t = correction;
  const double det = determinant(t);
  if (!(std::fabs(det) > 1e-12)) return offset;
  const Vec3 c0 = t.col(0), c1 = t.col(1), c2 = t.col(2);
  return {dot(offset, cross(c1, c2)) / det, dot(c0, cross(offset, c2)) / det,
          dot(c0, cross(c1, offset)) / det};
}

double MagCalibrator::applied_offset_var(const MagCalCoefficients& c) const noexcept {
  if (!(offset_var > 0.0)) return c.prior_offset_info > 0.0 ? 1.0 / c.prior_offset_info : 0.0;
  const Vec3 estimate{theta[kSoft], theta[kSoft + 1], theta[kSoft + 2]};
  return offset_var + squared_norm(estimate - offset) / 3.0;
}

std::optional<Vec3> MagCalibrator::update(const MagCalCoefficients& c, const Vec3& m,
                                          const Vec3& rate, const Quaternion& q_gyro,
                                          std::int64_t t_ns) noexcept {
  if (!c.enabled) return std::nullopt;
  const auto new_anchor = [&] {
    anchor_valid = true;
    anchor_mag = m;
    anchor_rate = rate;
    anchor_q_gyro = q_gyro;
    anchor_t_ns = t_ns;
  };
  if (!anchor_valid) {
    new_anchor();
    return std::nullopt;
  }
  // The angle θ between the anchor's sensor frame and the current one: the scalar part of
  // q⁻¹ q_anchor is the 4-vector dot product of the two, cos(θ/2) times their norms, so
  // sin²(θ/2) needs no quaternion product on the samples that form no pair.
  const double cos_half = q_gyro.w * anchor_q_gyro.w + q_gyro.x * anchor_q_gyro.x +
                          q_gyro.y * anchor_q_gyro.y + q_gyro.z * anchor_q_gyro.z;
  const double s2 =
      1.0 - cos_half * cos_half / (squared_norm(q_gyro) * squared_norm(anchor_q_gyro));
  const double dt = static_cast<double>(t_ns - anchor_t_ns) * 1e-9;
  if (s2 < c.sin_sq_half_min || dt > c.pair_max_s || !(dt > 0.0)) {
    // Too little rotation to learn from yet; an old anchor carries the gyro's drift, so a
    // slow turn starts over rather than pair across it.
    if (dt > c.pair_max_s || !(dt > 0.0)) new_anchor();
    return std::nullopt;
  }
  // The rotation that takes the anchor's sensor frame to the current one.
  const Mat3 r = to_matrix(conjugate(q_gyro) * anchor_q_gyro);
  const Vec3 mj = anchor_mag;
  const Vec3 wj = anchor_rate;
  new_anchor();

  // Rows of J (3 × kN) and y0 = m_i − R m_j: r(θ) = y0 + J θ.
  std::array<Vec3, kN> col{};
  const Cols ci = soft_columns(m);
  const Cols cj = soft_columns(mj);
  for (int k = 0; k < kSoft; ++k)
    col[static_cast<std::size_t>(k)] =
        ci[static_cast<std::size_t>(k)] - r * cj[static_cast<std::size_t>(k)];
  for (int k = 0; k < 3; ++k)
    col[static_cast<std::size_t>(kSoft + k)] =
        r.col(k) - Vec3{k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0};
  // The lag's column, from the current estimate of c (the product τ c is bilinear; c is known
  // far better than τ's small effect needs): c_true = c − τ ω × c.
  {
    const Mat3 t = soft_matrix(theta);
    const Vec3 d{theta[kSoft], theta[kSoft + 1], theta[kSoft + 2]};
    const Vec3 c_i = t * m - d, c_j = t * mj - d;
    col[kSoft + 3] = r * cross(wj, c_j) - cross(rate, c_i);
  }
  const Vec3 y0 = m - r * mj;
  Vec3 res = y0;
  for (int k = 0; k < kN; ++k)
    res += theta[static_cast<std::size_t>(k)] * col[static_cast<std::size_t>(k)];

  // A pair far off the rest (a disturbance: the field moved in the earth frame) is kept with a
  // weight that bounds its pull (Cauchy-like beyond 3σ of the running residual).
  const double z2 = squared_norm(res) * c.inv_residual_var;
  double w = 1.0;
  if (pairs >= 20) {
    // Whitened, |r|² of modelled noise alone has mean 3 (three axes): never bound below that.
    const double bound = 9.0 * std::max(residual_mean_sq, 3.0);
    if (z2 > bound) w = bound / z2;
    residual_mean_sq += 0.02 * (std::min(z2, bound) - residual_mean_sq);
  } else {
    residual_mean_sq += (z2 - residual_mean_sq) / static_cast<double>(pairs + 1);
  }
  ++pairs;

  // Forgetting multiplies the information by `forget` at every pair; instead of scaling all 54
  // sums each time, each new pair is added with weight 1 / forget^n (info_scale), and the sums
  // are brought back to scale before they could overflow and whenever they are solved.
  info_scale /= c.forget;
  if (info_scale > 1e100) rescale_info();
  const double wv = w * c.inv_residual_var * info_scale;
  info_rss += wv * squared_norm(y0);
  info_rows += 3.0 * w * info_scale;
  for (int i = 0; i < kN; ++i) {
    const Vec3& a = col[static_cast<std::size_t>(i)];
    rhs[static_cast<std::size_t>(i)] -= wv * dot(a, y0);
    for (int j = i; j < kN; ++j)
      info[static_cast<std::size_t>(packed(i, j))] += wv * dot(a, col[static_cast<std::size_t>(j)]);
  }

  // Solving is the expensive part (a 9 × 9 factorisation). Until the estimate is first good
  // enough to apply it changes fast, and the pairs' residuals and lag columns are taken at it,
  // so it follows every pair; after that it moves over tens of seconds, and is solved for at
  // most every solve_interval.
  if (applied && t_ns - solve_t_ns < c.solve_interval_ns) return std::nullopt;
  solve_t_ns = t_ns;

  // (info + Λ0) θ = rhs + Λ0 θ0.
  rescale_info();
  auto a = info;
  auto y = rhs;
  for (int i = 0; i < kN; ++i) {
    const double p = i < kSoft       ? c.prior_soft_info
                     : i < kSoft + 3 ? c.prior_offset_info
                                     : c.prior_lag_info;
    a[static_cast<std::size_t>(packed(i, i))] += p;
    y[static_cast<std::size_t>(i)] += p * prior[static_cast<std::size_t>(i)];
  }
  auto next = theta;
  if (!c.soft_iron)
    for (int k = 0; k < kSoft; ++k)
      next[static_cast<std::size_t>(k)] = prior[static_cast<std::size_t>(k)];
  std::array<double, kN> var{};
  if (!solve(a, y, c.soft_iron ? 0 : kSoft, kSoft, next, var)) return std::nullopt;
  theta = next;
  // The information assumes the modelled residual; what the pairs show is larger (the gyro's
  // drift over a pair, a field that is not quite one ellipsoid), and widens it: the variance
  // of unit weight, the weighted residual sum of squares at the solution over the degrees of
  // freedom. The sum at θ follows from the normal equations, Σ w |y0 + J θ|² =
  // Σ w |y0|² − 2 θᵀ rhs + θᵀ info θ, so no residual needs to be evaluated again; taken at the
  // solution, not at the estimates each pair met, it is not inflated by the misfit of the
  // first pairs, when the estimate was still far off.
  const int solved_params = c.soft_iron ? kN : kN - kSoft;
  double rss = info_rss;
  for (int i = 0; i < kN; ++i) {
    const double ti = theta[static_cast<std::size_t>(i)];
    rss -= 2.0 * ti * rhs[static_cast<std::size_t>(i)];
    rss += ti * ti * info[static_cast<std::size_t>(packed(i, i))];
    for (int j = i + 1; j < kN; ++j)
      rss += 2.0 * ti * theta[static_cast<std::size_t>(j)] *
             info[static_cast<std::size_t>(packed(i, j))];
  }
  const double dof = info_rows - static_cast<double>(solved_params);
  const double scale = dof > 0.0 ? std::max(1.0, rss / dof) : std::max(1.0, residual_mean_sq / 3.0);
  offset_var = scale * std::max({var[kSoft], var[kSoft + 1], var[kSoft + 2]});
  if (!(offset_var < c.apply_var)) return std::nullopt;
  const Mat3 t = soft_matrix(theta);
  const Vec3 d{theta[kSoft], theta[kSoft + 1], theta[kSoft + 2]};
  // Hysteresis: a change too small to matter to the heading is not applied (every change
  // disturbs the reference the samples are judged against).
  double dt_max = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      dt_max = std::max(dt_max, std::fabs(t(i, j) - correction(i, j)));
  if (applied && std::sqrt(squared_norm(d - offset)) < kOffsetStepUt && dt_max < kSoftStep &&
      std::fabs(theta[kSoft + 3] - lag_s) < kLagStepS)
    return std::nullopt;
  const Vec3 before = apply(m, rate);
  applied = true;
  correction = t;
  offset = d;
  lag_s = theta[kSoft + 3];
  lag_var = scale * var[kSoft + 3];
  return before;
}

void MagCalibrator::rescale_info() noexcept {
  const double k = 1.0 / info_scale;
  for (auto& v : info)
    v *= k;
  for (auto& v : rhs)
    v *= k;
  info_rss *= k;
  info_rows *= k;
  info_scale = 1.0;
}

void MagCalibrator::rotate_body(const Quaternion& r) noexcept {
  // Old body coordinates are R · new: T' = Rᵀ T R, d' = Rᵀ d. The information is about the old
  // axes; the estimate so far becomes the prior in the new ones.
  const Mat3 rm = to_matrix(r);
  const Mat3 t = transpose(rm) * correction * rm;
  const Vec3 d = transpose(rm) * offset;
  restart_from({{t(0, 0) - 1.0, t(1, 1) - 1.0, t(0, 1), t(0, 2), t(1, 2), d.x, d.y, d.z, lag_s},
                offset_var,
                lag_var},
               applied);
}

MagCalSnapshot MagCalibrator::snapshot() const noexcept {
  return {{correction(0, 0) - 1.0, correction(1, 1) - 1.0, correction(0, 1), correction(0, 2),
           correction(1, 2), offset.x, offset.y, offset.z, lag_s},
          offset_var,
          lag_var};
}

void MagCalibrator::restart_from(const MagCalSnapshot& s, bool apply_it) noexcept {
  prior = s.params;
  theta = prior;
  correction = soft_matrix(theta);
  offset = {theta[kSoft], theta[kSoft + 1], theta[kSoft + 2]};
  lag_s = theta[kSoft + 3];
  offset_var = s.offset_var;
  lag_var = s.lag_var;
  applied = apply_it;
  info = {};
  rhs = {};
  info_rss = 0.0;
  info_rows = 0.0;
  info_scale = 1.0;
  anchor_valid = false;
}

}  // namespace quatd::fusion
