// SPDX-License-Identifier: MIT
// Overlapping Allan deviation through the running integral θ_k = τ₀ Σ_{i<k} x_i: the
// difference of two adjacent cluster means is (θ_{k+2m} − 2 θ_{k+m} + θ_k) / τ, so each τ is
// one pass over the record. The mean is removed first so that θ stays small and the second
// differences lose no digits to a large bias.
//
// The fit is linear in the squared coefficients (N², B², K² multiply 1/τ, 2 ln 2/π and τ/3),
// so a weighted least-squares solve per subset of terms, keeping the best subset whose
// coefficients are all ≥ 0, finds the constrained optimum exactly; no iteration, no start value.
#include "allan_deviation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace quatd::quatctl {

double bias_instability_floor_factor() noexcept {
  return std::sqrt(2.0 * std::numbers::ln2 / std::numbers::pi);
}

std::vector<AllanPoint> allan_deviation(std::span<const double> x, double tau0_s,
                                        int points_per_decade) {
  if (!(tau0_s > 0.0) || !std::isfinite(tau0_s))
    throw std::invalid_argument("allan_deviation: the sample period must be > 0");
  if (points_per_decade < 1)
    throw std::invalid_argument("allan_deviation: points_per_decade must be >= 1");
  const std::size_t n = x.size();
  std::vector<AllanPoint> out;
  if (n < 3) return out;
  double mean = 0.0;
  for (const double v : x)
    mean += v;
  mean /= static_cast<double>(n);
  std::vector<double> theta(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    theta[i + 1] = theta[i] + (x[i] - mean) * tau0_s;

  const std::size_t m_max = (n - 1) / 2;
  const double step = std::pow(10.0, 1.0 / points_per_decade);
  double next = 1.0;
  std::size_t last_m = 0;
  while (true) {
    const auto m = static_cast<std::size_t>(std::llround(next));
    next *= step;
    if (m > m_max) break;
    if (m == last_m) continue;
    last_m = m;
    const std::size_t terms = n - 2 * m + 1;
    double sum = 0.0;
    for (std::size_t k = 0; k < terms; ++k) {
      const double d = theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k];
      sum += d * d;
    }
    const double tau = static_cast<double>(m) * tau0_s;
    const double avar = sum / (2.0 * tau * tau * static_cast<double>(terms));
    out.push_back({tau, std::sqrt(avar), static_cast<double>(n) / static_cast<double>(m)});
  }
  return out;
}

namespace {

constexpr std::size_t kTerms = 3;

// The model's basis functions: σ² = c₀/τ + c₁ + c₂ τ with c₀ = N², c₁ = 0.664² B², c₂ = K²/3.
std::array<double, kTerms> basis(double tau) noexcept {
  return {1.0 / tau, 1.0, tau};
}

// Solves the weighted least squares for the terms in `mask` (bit i = term i). Returns false
// when the system is singular.
bool solve_subset(std::span<const AllanPoint> pts, unsigned mask, std::array<double, kTerms>& c) {
  std::array<std::size_t, kTerms> idx{};
  std::size_t k = 0;
  for (std::size_t i = 0; i < kTerms; ++i)
    if (mask & (1u << i)) idx[k++] = i;
  // Residual (model − y)/y weighted by w: rows f_i / y, target 1.
  double a[kTerms][kTerms + 1] = {};
  for (const AllanPoint& p : pts) {
    const double y = p.adev * p.adev;
    const auto f = basis(p.tau_s);
    for (std::size_t r = 0; r < k; ++r) {
      const double fr = f[idx[r]] / y;
      for (std::size_t s = 0; s < k; ++s)
        a[r][s] += p.independent * fr * f[idx[s]] / y;
      a[r][k] += p.independent * fr;
    }
  }
  // Gaussian elimination with partial pivoting on at most a 3×3 system.
  for (std::size_t col = 0; col < k; ++col) {
    std::size_t piv = col;
    for (std::size_t r = col + 1; r < k; ++r)
      if (std::abs(a[r][col]) > std::abs(a[piv][col])) piv = r;
    if (!(std::abs(a[piv][col]) > 0.0)) return false;
    for (std::size_t s = 0; s <= k; ++s)
      std::swap(a[col][s], a[piv][s]);
    for (std::size_t r = 0; r < k; ++r) {
      if (r == col) continue;
      const double f = a[r][col] / a[col][col];
      for (std::size_t s = col; s <= k; ++s)
        a[r][s] -= f * a[col][s];
    }
  }
  c = {0.0, 0.0, 0.0};
  for (std::size_t r = 0; r < k; ++r)
    c[idx[r]] = a[r][k] / a[r][r];
  return true;
}

double cost(std::span<const AllanPoint> pts, const std::array<double, kTerms>& c) noexcept {
  double sum = 0.0;
  for (const AllanPoint& p : pts) {
    const auto f = basis(p.tau_s);
    const double model = c[0] * f[0] + c[1] * f[1] + c[2] * f[2];
    const double r = model / (p.adev * p.adev) - 1.0;
    sum += p.independent * r * r;
  }
  return sum;
}

}  // namespace

NoiseFit fit_noise(std::span<const AllanPoint> curve) {
  NoiseFit fit;
  std::vector<AllanPoint> pts;
  for (const AllanPoint& p : curve) {
    if (!(p.adev > 0.0) || !std::isfinite(p.adev)) continue;
    if (fit.adev_min == 0.0 || p.adev < fit.adev_min) {
      fit.adev_min = p.adev;
      fit.tau_min_s = p.tau_s;
    }
    // Fewer than ten independent clusters: the point's own error is ±25 % or worse.
    if (p.independent >= 10.0) {
      pts.push_back(p);
      fit.tau_max_s = std::max(fit.tau_max_s, p.tau_s);
    }
  }
  if (pts.empty()) return fit;
  std::array<double, kTerms> best{};
  double best_cost = INFINITY;
  for (unsigned mask = 1; mask < (1u << kTerms); ++mask) {
    std::array<double, kTerms> c{};
    if (!solve_subset(pts, mask, c)) continue;
    if (c[0] < 0.0 || c[1] < 0.0 || c[2] < 0.0) continue;
    const double e = cost(pts, c);
    if (e < best_cost) {
      best_cost = e;
      best = c;
    }
  }
  const double floor = bias_instability_floor_factor();
  fit.white = std::sqrt(best[0]);
  fit.bias_instability = std::sqrt(best[1]) / floor;
  fit.random_walk = std::sqrt(3.0 * best[2]);
  return fit;
}

double model_adev(const NoiseFit& fit, double tau_s) noexcept {
  const double floor = bias_instability_floor_factor() * fit.bias_instability;
  return std::sqrt(fit.white * fit.white / tau_s + floor * floor +
                   fit.random_walk * fit.random_walk * tau_s / 3.0);
}

}  // namespace quatd::quatctl
