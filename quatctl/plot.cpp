// SPDX-License-Identifier: MIT
// quatctl plot FILE -o OUT.svg: Euler angles over time of an orientation output (t,qw..qz) or
// of a raw log fused on the fly, with the truth dashed and the BROAD errors in a fourth panel
// when truth is available (the log's own q columns, or --truth LOG for an output file).
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "quatd/fusion/error_metrics.hpp"
#include "quatd/fusion/filter.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/output_file.hpp"
#include "quatd/recording/reader.hpp"
#include "svg_plot.hpp"

namespace quatd::quatctl {
namespace {

struct PlotOptions {
  std::string input;
  std::string output;
  std::string truth;
  std::string title;
  bool no_mag = false;
};

// Yaw and roll are not drawn where |pitch| is above this: at ±90° (gimbal lock) they are not
// defined, only their sum or difference is, and near it a small change of orientation swings
// them by up to 180° — spikes that are no error of the estimate. The error panel, which is not
// Euler-based, is drawn everywhere.
constexpr double kGimbalLockPitchDeg = 85.0;

struct Track {
  std::vector<double> t, yaw, pitch, roll;
  std::size_t near_gimbal_lock = 0;  ///< rows whose yaw and roll were left out
  void add(double time, const std::optional<fusion::Quaternion>& q) {
    t.push_back(time);
    if (!q) {
      yaw.push_back(std::nan(""));
      pitch.push_back(std::nan(""));
      roll.push_back(std::nan(""));
      return;
    }
    const auto e = fusion::to_euler(*q);
    pitch.push_back(e.pitch * kDeg);
    if (std::abs(e.pitch * kDeg) > kGimbalLockPitchDeg) {
      ++near_gimbal_lock;
      yaw.push_back(std::nan(""));
      roll.push_back(std::nan(""));
      return;
    }
    yaw.push_back(e.yaw * kDeg);
    roll.push_back(e.roll * kDeg);
  }
};

struct ErrorTrack {
  std::vector<double> t, total, heading, inclination;
  void add(double time, const std::optional<fusion::Quaternion>& est,
           const std::optional<fusion::Quaternion>& truth) {
    t.push_back(time);
    if (!est || !truth) {
      total.push_back(std::nan(""));
      heading.push_back(std::nan(""));
      inclination.push_back(std::nan(""));
      return;
    }
    const auto e = fusion::orientation_error(*est, *truth);
    total.push_back(e.total_rad * kDeg);
    heading.push_back(e.heading_rad * kDeg);
    inclination.push_back(e.inclination_rad * kDeg);
  }
};

std::optional<fusion::Quaternion> quaternion_cells(const recording::Row& row,
                                                   const std::array<std::size_t, 4>& c,
                                                   const std::string& file) {
  const int n = row.has(c[0]) + row.has(c[1]) + row.has(c[2]) + row.has(c[3]);
  if (n == 0) return std::nullopt;
  if (n != 4) throw recording::FormatError(file, row.line(), 0, "quaternion is partly empty");
  return fusion::Quaternion{row.value(c[0]), row.value(c[1]), row.value(c[2]), row.value(c[3])};
}

std::optional<std::array<std::size_t, 4>> quaternion_columns(const recording::Header& h) {
  const auto w = h.index("qw"), x = h.index("qx"), y = h.index("qy"), z = h.index("qz");
  if (!w || !x || !y || !z) return std::nullopt;
  return std::array<std::size_t, 4>{*w, *x, *y, *z};
}

bool is_raw_log(const recording::Header& h) {
  for (const char* c : {"gx", "gy", "gz", "ax", "ay", "az"}) {
    if (!h.index(c)) return false;
  }
  return true;
}

void run_plot(const PlotOptions& o) {
  using recording::Reader;
  using recording::ReaderOptions;
  ReaderOptions ropt;
  ropt.require_imu_columns = false;
  Reader in(o.input, ropt);
  if (!in.header().index("t")) throw UsageError(o.input + ": no 't' column");
  const std::size_t t_col = *in.header().index("t");
  const bool raw = is_raw_log(in.header());
  const auto q_cols = quaternion_columns(in.header());
  if (!raw && !q_cols) {
    throw UsageError(o.input + ": neither a raw IMU log (gx..az) nor an orientation (qw..qz)");
  }

  std::optional<Reader> truth_reader;
  std::optional<std::array<std::size_t, 4>> truth_cols;
  if (!o.truth.empty()) {
    truth_reader.emplace(o.truth, ropt);
    truth_cols = quaternion_columns(truth_reader->header());
    if (!truth_cols) throw UsageError(o.truth + ": no qw,qx,qy,qz truth columns");
  }

  std::optional<recording::ImuColumns> imu;
  std::optional<fusion::Filter> filter;
  if (raw) {
    imu.emplace(in.header(), in.path());
    fusion::Params p;
    p.use_mag = !o.no_mag;
    filter.emplace(p);
  }
  Track est, truth;
  ErrorTrack err;
  bool have_truth = false;
  while (const recording::Row* row = in.next()) {
    const double t = row->value(t_col);
    std::optional<fusion::Quaternion> q, q_truth;
    if (raw) {
      const auto r = imu->record(*row);
      filter->update({recording::seconds_to_ns(r.t_s), r.gyro, r.accel, r.mag});
      q = filter->orientation();
      if (!truth_reader) q_truth = r.truth;
    } else {
      q = quaternion_cells(*row, *q_cols, in.path());
    }
    if (truth_reader) {
      const recording::Row* tr = truth_reader->next();
      if (!tr) {
        throw UsageError(
            fmt::format("{} has more rows than {} (line {})", o.input, o.truth, row->line()));
      }
      const double tt = tr->value(*truth_reader->header().index("t"));
      if (std::abs(tt - t) > 1e-6) {
        throw UsageError(fmt::format("{}:{}: t={} but {}:{} has t={}: not the same samples",
                                     o.input, row->line(), t, o.truth, tr->line(), tt));
      }
      q_truth = quaternion_cells(*tr, *truth_cols, o.truth);
    }
    have_truth = have_truth || q_truth.has_value();
    est.add(t, q);
    truth.add(t, q_truth);
    err.add(t, q, q_truth);
  }

  const std::string what = raw ? "quatd filter" : "estimate";
  std::vector<Panel> panels;
  // The y ranges follow the data (a fixed ±180° would flatten a few degrees of motion or
  // error into a line); a wrapping angle's jumps at ±180° still break the line.
  const std::string gimbal_note =
      est.near_gimbal_lock + truth.near_gimbal_lock > 0
          ? fmt::format(" — not drawn where |pitch| > {:g}° (gimbal lock)", kGimbalLockPitchDeg)
          : "";
  const auto angle_panel = [&](const std::string& name, const std::vector<double>& e,
                               const std::vector<double>& tr, double wrap) {
    Panel p{name, "deg", {}, 0.0, 0.0};
    p.series.push_back({what, "#1f77b4", false, est.t, e, wrap});
    if (have_truth) p.series.push_back({"truth", "#d62728", true, truth.t, tr, wrap});
    panels.push_back(std::move(p));
  };
  angle_panel("Yaw (about up)" + gimbal_note, est.yaw, truth.yaw, 180.0);
  angle_panel("Pitch", est.pitch, truth.pitch, 0.0);
  angle_panel("Roll" + gimbal_note, est.roll, truth.roll, 180.0);
  if (have_truth) {
    panels.push_back({"Error vs truth",
                      "deg",
                      {{"total", "#222222", false, err.t, err.total, 0.0},
                       {"heading", "#ff7f0e", false, err.t, err.heading, 0.0},
                       {"inclination", "#2ca02c", false, err.t, err.inclination, 0.0}},
                      0.0,
                      0.0});
  }
  const std::string title = o.title.empty() ? o.input : o.title;
  const std::string svg = render_svg(title, panels);
  std::vector<std::string> inputs{o.input};
  if (!o.truth.empty()) inputs.push_back(o.truth);
  recording::OutputFile out(o.output, inputs);
  out.write(svg);
  out.commit();
}

}  // namespace

void add_plot_command(CLI::App& app) {
  auto opts = std::make_shared<PlotOptions>();
  auto* cmd = app.add_subcommand(
      "plot", "draw a log or an orientation output as an SVG: Euler angles, and errors vs truth");
  cmd->add_option("input", opts->input, "raw IMU log (fused on the fly) or t,qw,qx,qy,qz output")
      ->required();
  cmd->add_option("-o,--output", opts->output, "SVG file to write")->required();
  cmd->add_option("--truth", opts->truth, "log whose qw..qz columns are the truth (same rows)");
  cmd->add_option("--title", opts->title, "title (default: the input path)");
  cmd->add_flag("--no-mag", opts->no_mag, "when fusing a raw log, ignore the magnetometer");
  cmd->callback([opts] { run_plot(*opts); });
}

}  // namespace quatd::quatctl
