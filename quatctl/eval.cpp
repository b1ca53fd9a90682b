// SPDX-License-Identifier: MIT
// quatctl eval OUT.csv TRUTH.csv: BROAD errors (total / heading / inclination RMSE) of a fusion
// output against a log's truth. Rows are paired by order and must carry the same time, so an
// output that lost or reordered rows is an error rather than a silently shifted score.
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "quatd/fusion/error_metrics.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::quatctl {
namespace {

struct EvalOptions {
  std::string output;
  std::string truth;
  bool json = false;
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
    rms.add(fusion::orientation_error(*est, *ref));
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
  cmd->callback([opts] { run_eval(*opts); });
}

}  // namespace quatd::quatctl
