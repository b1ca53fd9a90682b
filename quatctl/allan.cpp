// SPDX-License-Identifier: MIT
// quatctl allan LOG [--kalibr OUT.yaml] [--plot OUT.svg] [--json]: noise characterisation of a
// static recording (docs/noise.md). Per axis of gyro and accelerometer: the Allan deviation and
// the white noise, bias instability and rate random walk fitted to it; the Kalibr/VINS noise
// model from them; a log–log plot with the fitted terms drawn.
//
// The record must be still and evenly sampled: a moving sensor's rotation would be read as
// noise and a gap as a jump, so both are refused with the reason rather than fitted.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "allan_deviation.hpp"
#include "commands.hpp"
#include "quatd/fusion/vec3.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/output_file.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::quatctl {
namespace {

struct AllanOptions {
  std::string log;
  std::string kalibr;
  std::string plot;
  bool json = false;
};

struct Channel {
  const char* sensor;  // "gyro" or "accel"
  char axis;
  std::vector<double> x;
  std::vector<AllanPoint> curve;
  NoiseFit fit;
};

struct Recording {
  std::array<Channel, 6> ch{{{"gyro", 'x', {}, {}, {}},
                             {"gyro", 'y', {}, {}, {}},
                             {"gyro", 'z', {}, {}, {}},
                             {"accel", 'x', {}, {}, {}},
                             {"accel", 'y', {}, {}, {}},
                             {"accel", 'z', {}, {}, {}}}};
  std::size_t samples = 0;
  double t0 = 0.0, t1 = 0.0;
  [[nodiscard]] double duration_s() const { return t1 - t0; }
  [[nodiscard]] double period_s() const { return duration_s() / static_cast<double>(samples - 1); }
};

// A sample interval beyond 1.5 periods is a lost sample; a record with more of them than this
// fraction is not evenly sampled enough for the cluster means to be comparable.
constexpr double kMaxGapFraction = 1e-3;
// How far the 1-s mean of the accelerometer may turn from the record's mean before the record
// counts as moving: 50× the turn that 300 µg/√Hz of noise gives a 1-s mean.
constexpr double kMaxTiltChangeDeg = 1.0;
// Rate random walk needs τ where it dominates: for MEMS parts that is 100–1000 s, and the fit
// uses τ up to a tenth of the record.
constexpr double kRecommendedRecordS = 2.0 * 3600.0;

Recording read(const std::string& path) {
  using recording::FormatError;
  recording::Reader reader(path);
  const recording::ImuColumns cols(reader.header(), reader.path());
  Recording r;
  std::vector<double> times;
  while (const recording::Row* row = reader.next()) {
    const recording::ImuRecord rec = cols.record(*row);
    if (!fusion::is_finite(rec.gyro) || !fusion::is_finite(rec.accel))
      throw FormatError(path, row->line(), 0, "a gyro or accelerometer value is not finite");
    times.push_back(rec.t_s);
    const std::array<double, 6> v{rec.gyro.x,  rec.gyro.y,  rec.gyro.z,
                                  rec.accel.x, rec.accel.y, rec.accel.z};
    for (std::size_t i = 0; i < 6; ++i)
      r.ch[i].x.push_back(v[i]);
  }
  r.samples = times.size();
  if (r.samples < 100)
    throw UsageError(
        fmt::format("{}: {} samples; the Allan deviation needs a long static "
                    "recording (at least minutes, ideally {:.0f} h)",
                    path, r.samples, kRecommendedRecordS / 3600.0));
  r.t0 = times.front();
  r.t1 = times.back();
  if (!(r.duration_s() > 0.0)) throw UsageError(fmt::format("{}: all samples have one time", path));
  const double period = r.period_s();
  std::size_t gaps = 0;
  for (std::size_t i = 1; i < times.size(); ++i)
    if (times[i] - times[i - 1] > 1.5 * period) ++gaps;
  if (static_cast<double>(gaps) > kMaxGapFraction * static_cast<double>(r.samples))
    throw UsageError(
        fmt::format("{}: {} gaps longer than 1.5 sample periods in {} samples; the "
                    "Allan deviation needs evenly spaced samples (record without "
                    "drops, or cut the log at the gaps)",
                    path, gaps, r.samples));
  return r;
}

// Refuses a record in which the sensor turned: the 1-s means of the specific force must keep
// one direction.
void check_still(const Recording& r, const std::string& path) {
  const auto per_window =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(1.0 / r.period_s())));
  fusion::Vec3 total;
  for (std::size_t i = 0; i < r.samples; ++i)
    total += {r.ch[3].x[i], r.ch[4].x[i], r.ch[5].x[i]};
  if (!(fusion::norm(total) > 0.0))
    throw UsageError(fmt::format("{}: the accelerometer reads zero", path));
  double worst_deg = 0.0;
  double worst_t = 0.0;
  for (std::size_t start = 0; start + per_window <= r.samples; start += per_window) {
    fusion::Vec3 w;
    for (std::size_t i = start; i < start + per_window; ++i)
      w += {r.ch[3].x[i], r.ch[4].x[i], r.ch[5].x[i]};
    if (!(fusion::norm(w) > 0.0)) continue;
    const double deg = fusion::angle_between(w, total) * 180.0 / std::numbers::pi;
    if (deg > worst_deg) {
      worst_deg = deg;
      worst_t = r.t0 + static_cast<double>(start) * r.period_s();
    }
  }
  if (worst_deg > kMaxTiltChangeDeg)
    throw UsageError(fmt::format(
        "{}: the sensor moved (gravity turned {:.1f}° from its mean near t = {:.1f} s); the "
        "Allan deviation needs a still recording: put the IMU down on something solid and "
        "record without touching it",
        path, worst_deg, worst_t));
}

const char* unit(const Channel& c) {
  return c.sensor[0] == 'g' ? "rad/s" : "m/s^2";
}

// The largest of the three axes: the conservative single number an estimator takes.
NoiseFit worst_of(const Recording& r, std::size_t first) {
  NoiseFit f;
  for (std::size_t i = first; i < first + 3; ++i) {
    f.white = std::max(f.white, r.ch[i].fit.white);
    f.bias_instability = std::max(f.bias_instability, r.ch[i].fit.bias_instability);
    f.random_walk = std::max(f.random_walk, r.ch[i].fit.random_walk);
  }
  return f;
}

std::string kalibr_yaml(const Recording& r, const std::string& log) {
  const NoiseFit g = worst_of(r, 0);
  const NoiseFit a = worst_of(r, 3);
  return fmt::format(
      "# IMU noise model from quatctl allan {} ({} samples at {:.3f} Hz over {:.0f} s).\n"
      "# Continuous-time values, the largest of the three axes, measured at rest; estimators\n"
      "# are usually given somewhat larger ones for a sensor in motion.\n"
      "accelerometer_noise_density: {:.6e}  # m/s^2/sqrt(Hz)\n"
      "accelerometer_random_walk: {:.6e}  # m/s^3/sqrt(Hz)\n"
      "gyroscope_noise_density: {:.6e}  # rad/s/sqrt(Hz)\n"
      "gyroscope_random_walk: {:.6e}  # rad/s^2/sqrt(Hz)\n"
      "rostopic: /imu0\n"
      "update_rate: {:.6g}  # Hz\n",
      log, r.samples, 1.0 / r.period_s(), r.duration_s(), a.white, a.random_walk, g.white,
      g.random_walk, 1.0 / r.period_s());
}

// --- the log–log plot ---------------------------------------------------------------------

struct LogAxes {
  double x_lo, x_hi, y_lo, y_hi;  // log10 of the range
  double left, top, width, height;
  [[nodiscard]] double px(double tau) const {
    return left + (std::log10(tau) - x_lo) / (x_hi - x_lo) * width;
  }
  [[nodiscard]] double py(double v) const {
    return top + (y_hi - std::log10(v)) / (y_hi - y_lo) * height;
  }
};

constexpr std::array<const char*, 3> kAxisColours{"#d62728", "#2ca02c", "#1f77b4"};

std::string polyline(const LogAxes& ax, const std::vector<std::pair<double, double>>& pts,
                     const char* colour, const char* extra) {
  std::string d;
  for (const auto& [t, v] : pts) {
    if (!(v > 0.0)) continue;
    d += fmt::format("{}{:.1f},{:.1f}", d.empty() ? "" : " ", ax.px(t), ax.py(v));
  }
  return fmt::format(
      "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\" {} points=\"{}\"/>\n", colour,
      extra, d);
}

std::string panel(const Recording& r, std::size_t first, double top) {
  double tlo = INFINITY, thi = 0.0, vlo = INFINITY, vhi = 0.0;
  for (std::size_t i = first; i < first + 3; ++i)
    for (const AllanPoint& p : r.ch[i].curve) {
      if (!(p.adev > 0.0)) continue;
      tlo = std::min(tlo, p.tau_s);
      thi = std::max(thi, p.tau_s);
      vlo = std::min(vlo, p.adev);
      vhi = std::max(vhi, p.adev);
    }
  if (!(thi > tlo) || !(vhi > 0.0)) return "";
  LogAxes ax{std::floor(std::log10(tlo)),
             std::ceil(std::log10(thi)),
             std::floor(std::log10(vlo) - 0.3),
             std::ceil(std::log10(vhi) + 0.3),
             90.0,
             top,
             620.0,
             300.0};
  std::string s = fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444\"/>\n",
      ax.left, ax.top, ax.width, ax.height);
  for (double e = ax.x_lo; e <= ax.x_hi; e += 1.0) {
    const double x = ax.left + (e - ax.x_lo) / (ax.x_hi - ax.x_lo) * ax.width;
    s += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#ddd\"/>"
        "<text x=\"{0:.1f}\" y=\"{3}\" font-size=\"11\" text-anchor=\"middle\">"
        "1e{4:.0f}</text>\n",
        x, ax.top, ax.top + ax.height, ax.top + ax.height + 14, e);
  }
  for (double e = ax.y_lo; e <= ax.y_hi; e += 1.0) {
    const double y = ax.top + (ax.y_hi - e) / (ax.y_hi - ax.y_lo) * ax.height;
    s += fmt::format(
        "<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"#ddd\"/>"
        "<text x=\"{3}\" y=\"{4:.1f}\" font-size=\"11\" text-anchor=\"end\">"
        "1e{5:.0f}</text>\n",
        ax.left, y, ax.left + ax.width, ax.left - 4, y + 4, e);
  }
  const Channel& c0 = r.ch[first];
  s += fmt::format(
      "<text x=\"{}\" y=\"{}\" font-size=\"13\">{}: Allan deviation ({}) against "
      "τ (s) — solid measured, dashed fitted, dotted its terms</text>\n",
      ax.left, ax.top - 8, c0.sensor, unit(c0));
  for (std::size_t i = first; i < first + 3; ++i) {
    const Channel& c = r.ch[i];
    const char* colour = kAxisColours[i - first];
    std::vector<std::pair<double, double>> meas, model, white, floor_line, walk;
    for (const AllanPoint& p : c.curve) {
      meas.emplace_back(p.tau_s, p.adev);
      model.emplace_back(p.tau_s, model_adev(c.fit, p.tau_s));
      white.emplace_back(p.tau_s, c.fit.white / std::sqrt(p.tau_s));
      floor_line.emplace_back(p.tau_s, bias_instability_floor_factor() * c.fit.bias_instability);
      walk.emplace_back(p.tau_s, c.fit.random_walk * std::sqrt(p.tau_s / 3.0));
    }
    const auto inside = [&](std::vector<std::pair<double, double>> v) {
      std::erase_if(v, [&](const auto& p) {
        return !(p.second > 0.0) || std::log10(p.second) < ax.y_lo ||
               std::log10(p.second) > ax.y_hi;
      });
      return v;
    };
    s += polyline(ax, meas, colour, "");
    s += polyline(ax, inside(model), colour, "stroke-dasharray=\"6,4\" stroke-opacity=\"0.8\"");
    for (const auto* term : {&white, &floor_line, &walk})
      s += polyline(ax, inside(*term), colour, "stroke-dasharray=\"1,3\" stroke-opacity=\"0.6\"");
    s += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"12\" fill=\"{}\">{}</text>\n",
                     ax.left + ax.width + 8, ax.top + 16 + 16 * static_cast<double>(i - first),
                     colour, c.axis);
  }
  return s;
}

std::string plot_svg(const Recording& r, const std::string& log) {
  std::string s =
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"760\" height=\"780\" "
      "font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s += fmt::format(
      "<text x=\"20\" y=\"22\" font-size=\"14\">quatctl allan {} — {} samples at "
      "{:.1f} Hz over {:.0f} s</text>\n",
      log, r.samples, 1.0 / r.period_s(), r.duration_s());
  s += panel(r, 0, 60.0);
  s += panel(r, 3, 440.0);
  s += "</svg>\n";
  return s;
}

// --- reports ------------------------------------------------------------------------------

nlohmann::json to_json(const Recording& r, const std::string& log) {
  nlohmann::json j;
  j["log"] = log;
  j["samples"] = r.samples;
  j["rate_hz"] = 1.0 / r.period_s();
  j["duration_s"] = r.duration_s();
  for (const Channel& c : r.ch) {
    nlohmann::json a;
    a["noise_density"] = c.fit.white;
    a["bias_instability"] = c.fit.bias_instability;
    a["random_walk"] = c.fit.random_walk;
    a["tau_min_s"] = c.fit.tau_min_s;
    a["adev_min"] = c.fit.adev_min;
    a["tau_fit_max_s"] = c.fit.tau_max_s;
    nlohmann::json curve = nlohmann::json::array();
    for (const AllanPoint& p : c.curve)
      curve.push_back({p.tau_s, p.adev});
    a["curve"] = std::move(curve);
    j[c.sensor][std::string(1, c.axis)] = std::move(a);
  }
  return j;
}

void print_table(const Recording& r, const std::string& log) {
  fmt::print("{}: {} samples at {:.3f} Hz over {:.0f} s\n", log, r.samples, 1.0 / r.period_s(),
             r.duration_s());
  fmt::print("{:<7}{:<5}{:>14}{:>13}{:>17}{:>16}{:>12}\n", "sensor", "axis", "noise density",
             "random walk", "bias instability", "min ADEV", "at tau (s)");
  for (const Channel& c : r.ch)
    fmt::print("{:<7}{:<5}{:>14.3e}{:>13.3e}{:>17.3e}{:>16.3e}{:>12.3g}\n", c.sensor, c.axis,
               c.fit.white, c.fit.random_walk, c.fit.bias_instability, c.fit.adev_min,
               c.fit.tau_min_s);
  const NoiseFit g = worst_of(r, 0);
  const NoiseFit a = worst_of(r, 3);
  fmt::print(
      "units: noise density rad/s/sqrt(Hz) (gyro), m/s^2/sqrt(Hz) (accel); random walk\n"
      "       rad/s^2/sqrt(Hz), m/s^3/sqrt(Hz); bias instability and ADEV rad/s, m/s^2\n");
  fmt::print("gyro: angle random walk {:.3g} deg/sqrt(h), bias instability {:.3g} deg/h\n",
             g.white * 180.0 / std::numbers::pi * 60.0,
             g.bias_instability * 180.0 / std::numbers::pi * 3600.0);
  fmt::print("accel: velocity random walk {:.3g} m/s/sqrt(h), bias instability {:.3g} mg\n",
             a.white * 60.0, a.bias_instability / 9.80665 * 1000.0);
  const double reach = r.duration_s() / 10.0;
  if (r.duration_s() < kRecommendedRecordS)
    fmt::print(
        "hint: the fit reads τ up to {:.0f} s (a tenth of the record). The random walk of a MEMS "
        "part dominates only from 100–1000 s on: record {:.0f} h or more, still, at a steady "
        "temperature, for trustworthy random-walk and bias-instability figures (the noise "
        "density needs only minutes).\n",
        reach, kRecommendedRecordS / 3600.0);
}

void run_allan(const AllanOptions& o) {
  Recording r = read(o.log);
  check_still(r, o.log);
  for (Channel& c : r.ch) {
    c.curve = allan_deviation(c.x, r.period_s());
    c.fit = fit_noise(c.curve);
    c.x = {};
  }
  // Never over the log they were computed from.
  const std::string inputs[] = {o.log};
  if (!o.kalibr.empty()) recording::write_output_file(o.kalibr, kalibr_yaml(r, o.log), inputs);
  if (!o.plot.empty()) recording::write_output_file(o.plot, plot_svg(r, o.log), inputs);
  if (o.json)
    fmt::print("{}\n", to_json(r, o.log).dump());
  else
    print_table(r, o.log);
}

}  // namespace

void add_allan_command(CLI::App& app) {
  auto o = std::make_shared<AllanOptions>();
  CLI::App* cmd = app.add_subcommand(
      "allan",
      "Noise characterisation of a static recording: Allan deviation per axis, noise "
      "density, bias instability, random walk (docs/noise.md)");
  cmd->add_option("log", o->log, "a still recording in the log format")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--kalibr", o->kalibr,
                  "write the noise model in the form Kalibr and VINS-style estimators read");
  cmd->add_option("--plot", o->plot, "write a log-log SVG of the curves and the fitted terms");
  cmd->add_flag("--json", o->json, "print the figures and curves as one JSON object");
  cmd->callback([o] { run_allan(*o); });
}

}  // namespace quatd::quatctl
