// SPDX-License-Identifier: MIT
// quatctl fuse IN.csv -o OUT.csv [--no-mag] [--no-aid] [--vehicle] [--calibration CAL.toml]
// [--online-calibration]: the daemon's filter (and calibration) over a log, one output row per
// input row (docs/log-format.md). Prints a one-screen summary on stderr, with the BROAD errors when
// the log carries truth.
#include <array>
#include <chrono>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "quatd/daemon/calibration.hpp"
#include "quatd/daemon/config.hpp"
#include "quatd/drivers/sample.hpp"
#include "quatd/fusion/error_metrics.hpp"
#include "quatd/fusion/filter.hpp"
#include "quatd/fusion/param_table.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"
#include "quatd/recording/writer.hpp"

namespace quatd::quatctl {
namespace {

struct FuseOptions {
  std::string input;
  std::string output;
  std::string calibration;
  bool no_mag = false;
  bool online_calibration = false;
  bool uncertainty = false;
  bool no_aid = false;
  bool vehicle = false;
  bool quiet = false;
  std::vector<std::string> filter;  ///< --filter KEY=VALUE, in order
};

/// The calibration file read and checked exactly as quatd reads it (--calibration).
daemon::Calibration load_calibration(const std::string& path) {
  if (path.empty()) return {};
  daemon::Config c;
  c.calibration_file = path;
  try {
    daemon::resolve_calibration_file(c);
  } catch (const daemon::ConfigError& e) {
    throw UsageError(fmt::format("--calibration: {}", e.what()));
  }
  return c.calibration;
}

void run_fuse(const FuseOptions& o) {
  using namespace quatd::recording;
  const auto start = std::chrono::steady_clock::now();
  Reader reader(o.input);
  const ImuColumns cols(reader.header(), reader.path());
  fusion::Params params;
  params.use_mag = !o.no_mag;
  params.mag_calibration = o.online_calibration;
  params.vehicle = o.vehicle;
  // The bounds never feed back into the estimate: without --uncertainty they are not computed.
  params.track_uncertainty = o.uncertainty;
  for (const auto& kv : o.filter) {
    const auto eq = kv.find('=');
    const auto error = eq == std::string::npos
                           ? std::optional<std::string>(fmt::format("'{}': expected KEY=VALUE", kv))
                           : fusion::set_param(params, std::string_view(kv).substr(0, eq),
                                               std::string_view(kv).substr(eq + 1));
    if (error) throw UsageError("--filter " + *error);
  }
  const bool aid = cols.has_speed() && !o.no_aid;
  fusion::Filter filter(params);
  const daemon::Calibration calibration = load_calibration(o.calibration);
  // Asked once, not per sample: without a calibration each sample goes to the filter as read.
  const bool calibrated = !calibration.is_identity();

  Header out_header;
  out_header.comments.push_back(fmt::format(
      "source=quatctl fuse {}{}{}{}{}{}{}{}", o.input, o.no_mag ? " --no-mag" : "",
      o.uncertainty ? " --uncertainty" : "", o.vehicle ? " --vehicle" : "",
      o.no_aid ? " --no-aid" : "", o.calibration.empty() ? "" : " --calibration " + o.calibration,
      o.online_calibration ? " --online-calibration" : "",
      o.filter.empty() ? "" : " --filter " + fmt::format("{}", fmt::join(o.filter, " --filter "))));
  if (auto rate = reader.header().meta("rate_hz"))
    out_header.comments.push_back("rate_hz=" + *rate);
  out_header.columns = {"t", "qw", "qx", "qy", "qz"};
  if (o.uncertainty) {
    out_header.columns.push_back("incl95_deg");
    out_header.columns.push_back("head95_deg");
  }
  // Refused before anything is written: `-o IN` (or a link to it) would destroy the log.
  Writer writer(o.output, out_header, std::span(&o.input, 1));

  const std::size_t t_col = *reader.header().index("t");
  fusion::ErrorRms moving;
  std::size_t rows = 0, mag_rows = 0;
  double first_t = 0.0, last_t = 0.0;
  while (const Row* row = reader.next()) {
    const ImuRecord r = cols.record(*row);
    const drivers::Sample raw{seconds_to_ns(r.t_s), r.gyro, r.accel, r.mag, {}, 0};
    fusion::ImuSample sample = (calibrated ? calibration.apply(raw) : raw).imu();
    if (aid) sample.speed_m_s = r.speed_m_s;
    filter.update(sample);
    const fusion::Quaternion q = filter.orientation();
    writer.cell(row->text(t_col));
    writer.cells(std::array{q.w, q.x, q.y, q.z});
    if (o.uncertainty) {
      const fusion::Uncertainty u = filter.uncertainty();
      writer.cells(std::array{u.incl95_rad() * kDeg, u.head95_rad() * kDeg});
    }
    writer.end_row();
    // Only what the summary reports is computed: the error of the scored rows.
    if (r.truth && r.movement.value_or(true) && !o.quiet) {
      moving.add(fusion::orientation_error(q, *r.truth));
    }
    if (r.mag) ++mag_rows;
    if (rows++ == 0) first_t = r.t_s;
    last_t = r.t_s;
  }
  writer.close();
  if (o.quiet) return;
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto& d = filter.diagnostics();
  fmt::print(stderr, "fused {} samples ({:.1f} s of data) in {:.3f} s -> {}\n", rows,
             last_t - first_t, secs, o.output);
  // The mode is what the run was, not the state of its last sample: a 9D log whose field is
  // disturbed at the end is still a 9D fusion.
  std::string mode;
  if (o.no_mag) {
    mode = "6D (--no-mag)";
  } else if (mag_rows == 0) {
    mode = "6D (no magnetometer in the log)";
  } else {
    mode = fmt::format("9D (magnetometer in {} of {} samples; at the end {})", mag_rows, rows,
                       d.mag_used ? "heading tied to magnetic north"
                                  : "field disturbed, heading held by the gyro");
  }
  if (aid) fmt::print(stderr, "speed aiding: from the log's speed column\n");
  fmt::print(stderr, "mode: {}; rejected samples: {}; gyro bias [rad/s]: {:+.5f} {:+.5f} {:+.5f}\n",
             mode, d.rejected_samples, d.gyro_bias.x, d.gyro_bias.y, d.gyro_bias.z);
  const auto e = fusion::to_euler(filter.orientation());
  fmt::print(stderr, "final orientation: yaw {:+.2f} deg, pitch {:+.2f} deg, roll {:+.2f} deg\n",
             e.yaw * kDeg, e.pitch * kDeg, e.roll * kDeg);
  if (moving.count()) {
    fmt::print(stderr,
               "error vs truth (RMS over {} {}rows): total {:.2f} deg, heading {:.2f} deg, "
               "inclination {:.2f} deg (max {:.2f} deg)\n",
               moving.count(), cols.has_movement() ? "movement " : "", moving.total_deg(),
               moving.heading_deg(), moving.inclination_deg(), moving.inclination_max_deg());
  }
}

}  // namespace

void add_fuse_command(CLI::App& app) {
  auto opts = std::make_shared<FuseOptions>();
  auto* cmd = app.add_subcommand("fuse", "run the orientation filter over a recorded log");
  cmd->add_option("input", opts->input, "input log (CSV, docs/log-format.md; '-' for stdin)")
      ->required();
  cmd->add_option("-o,--output", opts->output, "output CSV t,qw,qx,qy,qz ('-' for stdout)")
      ->required();
  cmd->add_flag("--no-mag", opts->no_mag, "ignore magnetometer columns (6D fusion)");
  cmd->add_flag("--online-calibration", opts->online_calibration,
                "learn the magnetometer's hard iron, soft iron and lag while fusing "
                "(docs/calibration.md \"Online calibration\")");
  cmd->add_flag("--uncertainty", opts->uncertainty,
                "add the columns incl95_deg,head95_deg: 95 % bounds of the inclination and "
                "heading errors (docs/uncertainty.md)");
  cmd->add_flag("--no-aid", opts->no_aid, "ignore a speed column (no speed aiding)");
  cmd->add_flag("--vehicle", opts->vehicle,
                "vehicle mode: hold turns and braking out of the tilt estimate (docs/vehicle.md)");
  cmd->add_option("--calibration", opts->calibration,
                  "apply a calibration file (quatctl calibrate) before fusion, as quatd does");
  cmd->add_option("--filter", opts->filter,
                  "KEY=VALUE: set a filter parameter, as quatd's [filter] KEY (repeatable; "
                  "docs/configuration.md)");
  cmd->add_flag("-q,--quiet", opts->quiet, "print no summary");
  cmd->callback([opts] { run_fuse(*opts); });
}

}  // namespace quatd::quatctl
