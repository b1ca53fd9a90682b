// SPDX-License-Identifier: MIT
// quatctl get / quatctl status: one record of the latest sample, or the daemon's STATUS, for
// people by default and as the daemon's own JSON line with --json. `get` subscribes in the
// binary encoding before it polls so that the poll answer (always JSON) is in the requested
// format and frame and cannot be confused with a streamed record.
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "daemon_client.hpp"

namespace quatd::quatctl {
namespace {

using nlohmann::json;

struct GetOptions {
  DaemonAddress address;
  std::string format = "quaternion";
  std::string frame;
  std::string body;
  std::optional<double> at;  ///< --at T: the orientation at that instant, not the latest
  bool utc = false;          ///< T is UTC seconds since 1970, not the records' t
  bool degrees = false;
  bool json = false;
};

struct StatusOptions {
  DaemonAddress address;
  bool json = false;
};

/// A tenth of a hertz keeps the subscription's own frames rare; request() skips them anyway.
constexpr double kGetWatchRateHz = 0.1;

void run_get(const GetOptions& o) {
  client::WatchOptions w;
  w.format = format_option(o.format);
  if (!o.frame.empty()) w.frame = frame_option(o.frame);
  if (!o.body.empty()) w.body = body_option(o.body);
  w.binary = true;
  w.rate_hz = kGetWatchRateHz;
  w.source = o.address.source;
  auto conn = connect_to_daemon(o.address);
  conn.watch(w, kAnswerTimeoutMs);
  if (o.utc && !o.at) throw UsageError("--utc needs --at");
  if (o.at && w.format == client::FrameFormat::kRaw)
    throw UsageError("--at: the raw format has no orientation (use another --format)");
  if (o.at && !std::isfinite(*o.at)) throw UsageError("--at: must be a finite number of seconds");
  const std::string answer = w.format == client::FrameFormat::kRaw ? "SAMPLE" : "ORIENTATION";
  const std::string line =
      o.at ? conn.get_at(*o.at, o.utc, kAnswerTimeoutMs)
           : conn.request(R"({"cmd":"poll"})", answer, kAnswerTimeoutMs, "poll");
  if (o.json) {
    fmt::print("{}\n", line);
    return;
  }
  const auto r = client::parse_record(line);
  if (!r) throw std::runtime_error(fmt::format("unexpected answer from quatd: {}", line));
  const PrintOptions print{o.degrees};
  fmt::print("{}\n{}\n", record_header(r->format, print), record_line(*r, print));
}

std::string num(const json& j, const char* key, const char* unit = "") {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return "-";
  if (it->is_number_float()) return fmt::format("{:.1f}{}", it->get<double>(), unit);
  return fmt::format("{}{}", it->dump(), unit);
}

std::string flags_text(const json& j) {
  std::vector<std::string> out;
  if (j.is_array())
    for (const auto& f : j)
      out.push_back(f.is_string() ? f.get<std::string>() : f.dump());
  return out.empty() ? "-" : fmt::format("{}", fmt::join(out, ", "));
}

void print_calibration(const json& c) {
  if (!c.is_object() || c.empty()) return;
  const json file = c.value("file", json());
  const bool identity = c.value("identity", true);
  if (!file.is_string()) {
    fmt::print("calib     {}\n",
               identity ? "none (raw sensor values)" : "inline [calibration] keys");
    return;
  }
  fmt::print("calib     {}\n", file.get<std::string>());
  const json q = c.value("quality", json());
  if (!q.is_object()) return;
  std::vector<std::string> parts;
  if (q.contains("sensors")) parts.push_back(q.value("sensors", std::string()));
  if (q.contains("date")) parts.push_back(q.value("date", std::string()));
  if (q.contains("accel_coverage_pct"))
    parts.push_back(fmt::format("accel coverage {} residual {}", num(q, "accel_coverage_pct", " %"),
                                num(q, "accel_residual_pct", " %")));
  if (q.contains("mag_coverage_pct"))
    parts.push_back(fmt::format("mag coverage {} residual {}, field {}",
                                num(q, "mag_coverage_pct", " %"), num(q, "mag_residual_pct", " %"),
                                num(q, "field_ut", " µT")));
  fmt::print("          {}\n", fmt::format("{}", fmt::join(parts, "; ")));
}

// The online magnetometer calibration (STATUS "online_calibration"): nothing when it is off.
void print_online_calibration(const json& o) {
  if (!o.is_object()) return;
  if (!o.value("applied", false)) {
    fmt::print("online    learning ({} pairs; turn the sensor)\n", num(o, "pairs"));
    return;
  }
  const json b = o.value("hard_iron_uT", json::array());
  if (!b.is_array() || b.size() != 3 || !b[0].is_number() || !b[1].is_number() || !b[2].is_number())
    return;
  fmt::print("online    hard iron {:+.2f} {:+.2f} {:+.2f} µT (±{}), lag {}; {} pairs\n",
             b[0].get<double>(), b[1].get<double>(), b[2].get<double>(),
             num(o, "hard_iron_sd_uT", " µT"), num(o, "lag_ms", " ms"), num(o, "pairs"));
}

void print_status(const json& s) {
  const json source = s.value("source", json::object());
  const json filter = s.value("filter", json::object());
  fmt::print("quatd {} (protocol {}), up {}, {}\n", s.value("release", "?"), num(s, "proto"),
             num(s, "uptime_s", " s"), s.value("state", "?"));
  fmt::print("source    {}\n", source.value("uri", "?"));
  fmt::print("          {} — {}\n", source.value("state", "?"),
             source.value("description", std::string("-")));
  std::vector<std::string> counters;
  const json counter_map = source.value("counters", json::object());
  for (const auto& [k, v] : counter_map.items())
    counters.push_back(fmt::format("{} {}", k, v.dump()));
  fmt::print("counters  {}\n",
             counters.empty() ? "-" : fmt::format("{}", fmt::join(counters, ", ")));
  fmt::print("input     {} Hz, {} samples, {} bad frames{}\n", num(s, "rate_hz"), num(s, "samples"),
             num(s, "bad_frames"), s.value("stale", false) ? ", STALE" : "");
  fmt::print("flags     {}\n", flags_text(s.value("flags", json::array())));
  // With several IMUs, a line each (the lines above are the first one's).
  const json sources = s.value("sources", json::array());
  if (sources.is_array() && sources.size() > 1)
    for (const auto& src : sources)
      fmt::print("source {:<10} {}, {} Hz, {} samples, {} restarts{}\n",
                 src.value("name", std::string("?")), src.value("state", std::string("?")),
                 num(src, "rate_hz"), num(src, "samples"), num(src, "restarts"),
                 src.value("failure", json()).is_string()
                     ? fmt::format(" (last failure: {})", src["failure"].get<std::string>())
                     : std::string());
  std::vector<std::string> state;
  for (const char* k : {"initializing", "rest", "accel_rejected", "mag_rejected", "mag_used"})
    if (filter.value(k, false)) state.emplace_back(k);
  fmt::print("filter    {}; {} samples, {} rejected, {} reinitialisations\n",
             state.empty() ? "tracking" : fmt::format("{}", fmt::join(state, ", ")),
             num(filter, "samples"), num(filter, "rejected_samples"),
             num(filter, "reinitialisations"));
  const json validity = s.value("validity", json::object());
  if (validity.is_object() && !validity.empty()) {
    const json changes = validity.value("changes", json::object());
    fmt::print("validity  attitude {}, heading {}; changes: attitude {}, heading {}\n",
               validity.value("attitude_valid", false) ? "valid" : "NOT valid",
               validity.value("heading_valid", false) ? "valid" : "NOT valid",
               num(changes, "attitude_valid"), num(changes, "heading_valid"));
  }
  const json events = s.value("events", json::object());
  if (events.is_object() && !events.empty())
    fmt::print("events    {} saturated, {} after a gap, {} time estimated, {} rejected\n",
               num(events, "saturated_samples"), num(events, "after_gap_samples"),
               num(events, "time_estimated_samples"), num(events, "rejected_samples"));
  const json latency = s.value("latency", json());
  if (latency.is_object())
    fmt::print("latency   p50 {}, p99 {}, max {} (measurement to publication, last {} samples)\n",
               num(latency, "p50_us", " µs"), num(latency, "p99_us", " µs"),
               num(latency, "max_us", " µs"), num(latency, "samples"));
  const json time = s.value("time", json::object());
  if (time.is_object() && !time.empty())
    fmt::print("time      t on the {} clock; {} wall-clock steps\n",
               time.value("clock", std::string("?")), num(time, "clock_steps"));
  const json bias = s.value("gyro_bias", json::array());
  if (bias.is_array() && bias.size() == 3 && bias[0].is_number() && bias[1].is_number() &&
      bias[2].is_number()) {
    fmt::print("gyro bias {:.5f} {:.5f} {:.5f} rad/s ({:.3f} {:.3f} {:.3f} deg/s)\n",
               bias[0].get<double>(), bias[1].get<double>(), bias[2].get<double>(),
               bias[0].get<double>() * kDeg, bias[1].get<double>() * kDeg,
               bias[2].get<double>() * kDeg);
  }
  print_calibration(s.value("calibration", json::object()));
  print_online_calibration(s.value("online_calibration", json()));
  fmt::print("clients   {} connected, {} watching; dropped {} for this client, {} for all\n",
             num(s, "clients"), num(s, "watching"), num(s, "dropped"),
             num(s, "dropped_all_clients"));
}

void run_status(const StatusOptions& o) {
  auto conn = connect_to_daemon(o.address);
  const std::string line = conn.request(R"({"cmd":"status"})", "STATUS", kAnswerTimeoutMs);
  if (o.json) {
    fmt::print("{}\n", line);
    return;
  }
  const json s = json::parse(line, nullptr, false);
  if (s.is_discarded() || !s.is_object())
    throw std::runtime_error(fmt::format("unexpected answer from quatd: {}", line));
  print_status(s);
}

}  // namespace

void add_query_commands(CLI::App& app) {
  auto get = std::make_shared<GetOptions>();
  auto* g = app.add_subcommand("get",
                               "print the latest orientation (or sample) of a running "
                               "quatd");
  g->footer(
      "Columns as for quatctl watch; the flags include 'stale' when no sample arrived "
      "for output.stale_after_s.\nExit status: 0 ok, 2 bad usage, 1 cannot connect or no "
      "sample yet.");
  add_address_options(*g, get->address);
  g->add_option("--format", get->format, "quaternion, matrix, euler or raw")
      ->default_str("quaternion");
  g->add_option("--frame", get->frame,
                "earth frame ENU, NED or NWU (default: the daemon's "
                "output.frame)");
  g->add_option("--body", get->body, "body axes FLU or FRD (default: the daemon's output.body)");
  g->add_option("--at", get->at,
                "the orientation at instant T (s, the records' t; interpolated from the "
                "daemon's last 2 s)");
  g->add_flag("--utc", get->utc, "--at is UTC seconds since 1970 (the records' utc)");
  g->add_flag("--deg", get->degrees, "euler angles in degrees and gyro rates in deg/s");
  g->add_flag("--json", get->json, "the record as the daemon sent it (one JSON line)");
  g->callback([get] { run_get(*get); });

  auto st = std::make_shared<StatusOptions>();
  auto* s = app.add_subcommand("status", "print a running quatd's health and counters");
  s->footer(
      "Fields are described in docs/protocol.md (status).\nExit status: 0 ok, 2 bad "
      "usage, 1 cannot connect.");
  add_address_options(*s, st->address);
  s->add_flag("--json,--compact", st->json,
              "the STATUS record as the daemon sent it (one JSON "
              "line)");
  s->callback([st] { run_status(*st); });
}

}  // namespace quatd::quatctl
