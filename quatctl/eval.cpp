// SPDX-License-Identifier: MIT
// quatctl eval OUT.csv TRUTH.csv: BROAD errors (total / heading / inclination RMSE) of a fusion
// output against a log's truth. Rows are paired by order and must carry the same time, so an
// output that lost or reordered rows is an error rather than a silently shifted score.
#include <charconv>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "quatd/fusion/error_metrics.hpp"
#include "quatd/fusion/uncertainty.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::quatctl {
namespace {

struct EvalOptions {
  std::string output;
  std::string truth;
  bool json = false;
  bool uncertainty = false;
};

// Times are written with microsecond resolution (docs/log-format.md); half of that absorbs the
// rounding of a tool that re-printed them.
constexpr double kTimeToleranceS = 0.5e-6;

struct QuatColumns {
  std::size_t t, w, x, y, z;
};

QuatColumns quat_columns(const recording::Reader& r, const char* what) {
  const auto& h = r.header();
  const auto need = [&](const char* name) {
    const auto i = h.index(name);
    if (!i)
      throw recording::FormatError(r.path(), 0, 0,
                                   fmt::format("{} has no '{}' column", what, name));
    return *i;
  };
  return {need("t"), need("qw"), need("qx"), need("qy"), need("qz")};
}

// The bound columns of `quatctl fuse --uncertainty` (degrees).
struct BoundColumns {
  std::size_t incl = 0, head = 0;
};

BoundColumns bound_columns(const recording::Reader& r) {
  const auto& h = r.header();
  const auto incl = h.index("incl95_deg");
  const auto head = h.index("head95_deg");
  if (!incl || !head)
    throw recording::FormatError(
        r.path(), 0, 0,
        "--uncertainty: output has no incl95_deg,head95_deg columns (quatctl fuse --uncertainty)");
  return {*incl, *head};
}

// The reader parses only the log format's own numeric columns; a bound cell is text to it.
std::optional<double> number_of(std::string_view text) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc{} || end != text.data() + text.size() || !(v >= 0.0)) return std::nullopt;
  return v;
}

std::optional<fusion::Quaternion> quat_of(const recording::Row& row, const QuatColumns& c) {
  if (!row.has(c.w) || !row.has(c.x) || !row.has(c.y) || !row.has(c.z)) return std::nullopt;
  return fusion::Quaternion{row.value(c.w), row.value(c.x), row.value(c.y), row.value(c.z)};
}

void run_eval(const EvalOptions& o) {
  using recording::FormatError;
  recording::ReaderOptions ro;
  ro.require_imu_columns = false;
  recording::Reader out(o.output, ro);
  recording::Reader truth(o.truth, ro);
  const QuatColumns oc = quat_columns(out, "output");
  const QuatColumns tc = quat_columns(truth, "truth log");
  const bool bounds = o.uncertainty;
  const BoundColumns bc = bounds ? bound_columns(out) : BoundColumns{};
  fusion::BoundCoverage incl_cover;
  fusion::BoundCoverage head_cover;
  const std::optional<std::size_t> movement = truth.header().index("movement");

  fusion::ErrorRms rms;
  std::size_t rows = 0;
  std::size_t skipped = 0;
  for (;;) {
    const recording::Row* orow = out.next();
    // The output row is a view valid until the next out.next(); copy what is needed first.
    if (!orow) {
      if (truth.next())
        throw FormatError(truth.path(), 0, 0,
                          fmt::format("truth log has more rows than the output ({} rows)", rows));
      break;
    }
    const std::size_t oline = orow->line();
    const double ot = orow->value(oc.t);
    const std::optional<fusion::Quaternion> est = quat_of(*orow, oc);
    double incl95 = 0.0, head95 = 0.0;
    if (bounds) {
      const auto incl = number_of(orow->text(bc.incl));
      const auto head = number_of(orow->text(bc.head));
      if (!incl || !head)
        throw FormatError(out.path(), oline, (incl ? bc.head : bc.incl) + 1,
                          "a bound cell is not a number >= 0");
      incl95 = *incl / kDeg;
      head95 = *head / kDeg;
    }
    const recording::Row* trow = truth.next();
    if (!trow)
      throw FormatError(out.path(), oline, 0,
                        fmt::format("output has more rows than the truth log ({} rows)", rows));
    ++rows;
    const double tt = trow->value(tc.t);
    if (!(std::fabs(ot - tt) <= kTimeToleranceS))
      throw FormatError(out.path(), oline, oc.t + 1,
                        fmt::format("t = {} does not match t = {} on line {} of {}", ot, tt,
                                    trow->line(), truth.path()));
    if (!est) throw FormatError(out.path(), oline, 0, "output row has an empty orientation cell");
    if (movement && !(trow->has(*movement) && trow->value(*movement) == 1.0)) continue;
    const std::optional<fusion::Quaternion> ref = quat_of(*trow, tc);
    if (!ref) {
      ++skipped;
      continue;
    }
    const fusion::OrientationError e = fusion::orientation_error(*est, *ref);
    rms.add(e);
    incl_cover.add(e.inclination_rad, incl95);
    head_cover.add(e.heading_rad, head95);
  }
  if (rms.count() == 0)
    throw FormatError(
        truth.path(), 0, 0,
        movement ? "no row with movement == 1 and truth to score" : "no row with truth to score");

  if (o.json) {
    nlohmann::json j;
    j["rows"] = rows;
    j["scored"] = rms.count();
    j["skipped_no_truth"] = skipped;
    j["movement_only"] = movement.has_value();
    j["total_deg"] = rms.total_deg();
    j["heading_deg"] = rms.heading_deg();
    j["inclination_deg"] = rms.inclination_deg();
    if (bounds) {
      j["inclination_within95"] = incl_cover.fraction_within();
      j["incl95_mean_deg"] = incl_cover.mean_bound() * kDeg;
      j["heading_within95"] = head_cover.fraction_within();
      j["head95_mean_deg"] = head_cover.mean_bound() * kDeg;
    }
    j["inclination_max_deg"] = rms.inclination_max_deg();
    fmt::print("{}\n", j.dump());
    return;
  }
  fmt::print("rows {}, scored {}{}, skipped (no truth) {}\n", rows, rms.count(),
             movement ? " (movement == 1)" : "", skipped);
  fmt::print("{:<12} {:>9}\n", "error", "RMSE deg");
  fmt::print("{:<12} {:>9.3f}\n", "total", rms.total_deg());
  fmt::print("{:<12} {:>9.3f}\n", "heading", rms.heading_deg());
  fmt::print("{:<12} {:>9.3f}\n", "inclination", rms.inclination_deg());
  if (bounds) {
    fmt::print("{:<12} {:>9} {:>14} {:>11}\n", "95 % bound", "within %", "mean bound deg",
               "bound/RMSE");
    const auto line = [](const char* name, const fusion::BoundCoverage& c, double rmse_deg) {
      fmt::print("{:<12} {:>9.1f} {:>14.3f} {:>11.2f}\n", name, 100.0 * c.fraction_within(),
                 c.mean_bound() * kDeg, c.mean_bound() * kDeg / rmse_deg);
    };
    line("inclination", incl_cover, rms.inclination_deg());
    line("heading", head_cover, rms.heading_deg());
  }
  fmt::print("{:<12} {:>9.3f}\n", "incl. max", rms.inclination_max_deg());
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto opts = std::make_shared<EvalOptions>();
  auto* cmd = app.add_subcommand(
      "eval", "BROAD orientation errors (RMSE, degrees) of a fusion output against a log's truth");
  cmd->add_option("output", opts->output, "fusion output CSV t,qw,qx,qy,qz")->required();
  cmd->add_option("truth", opts->truth, "log with t and truth columns qw,qx,qy,qz")->required();
  cmd->add_flag("--json", opts->json, "print one JSON object instead of the table");
  cmd->add_flag("--uncertainty", opts->uncertainty,
                "also check the 95 % bounds of quatctl fuse --uncertainty: the fraction of "
                "scored rows within them and their mean");
  cmd->callback([opts] { run_eval(*opts); });
}

}  // namespace quatd::quatctl
