// SPDX-License-Identifier: MIT
// quatctl watch: subscribe to a running quatd and print its stream, as aligned columns for
// people or (--json) one record per line exactly as the daemon sent it, for scripts. Output is
// flushed per record so that a pipe sees each one when it arrives.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "daemon_client.hpp"

namespace quatd::quatctl {
namespace {

struct WatchCliOptions {
  DaemonAddress address;
  std::string format = "quaternion";
  double rate_hz = 0;
  std::optional<std::uint64_t> count;
  std::string frame;
  std::string body;
  std::string extras;
  bool degrees = false;
  bool json = false;
  double timeout_s = 0;
};

constexpr int kPollSliceMs = 500;

void run_watch(const WatchCliOptions& o) {
  if (o.rate_hz < 0) throw UsageError("--rate must be >= 0 Hz");
  if (o.timeout_s < 0) throw UsageError("--timeout must be >= 0 s");
  if (o.count && *o.count == 0) throw UsageError("--count must be at least 1");
  client::WatchOptions w;
  w.format = format_option(o.format);
  w.rate_hz = o.rate_hz;
  if (!o.frame.empty()) w.frame = frame_option(o.frame);
  if (!o.body.empty()) w.body = body_option(o.body);
  if (!o.extras.empty()) w.extras = extras_option(o.extras);
  w.source = o.address.source;
  auto conn = connect_to_daemon(o.address);
  conn.watch(w, kAnswerTimeoutMs);
  // What happens to a redundant output is said on stderr; stdout keeps only records.
  conn.on_other_lines([](std::string_view text) {
    const auto j = nlohmann::json::parse(text, nullptr, false);
    if (!j.is_object() || j.value("class", "") != "REDUNDANCY") return;
    const std::string event = j.value("event", ""), member = j.value("member", "");
    std::string what =
        event == "failover" ? fmt::format("failover from {} to {}", j.value("from", ""), member)
        : event == "disagreement" ? fmt::format("{} and {} disagree", member, j.value("with", ""))
                                  : fmt::format("{} {}", member, event);
    fmt::print(stderr, "quatctl: redundant {}: {} ({})\n", j.value("source", ""), what,
               j.value("reason", ""));
  });

  const PrintOptions print{o.degrees, w.extras};
  if (!o.json) fmt::print("{}\n", record_header(w.format, print));
  std::uint64_t n = 0;
  double quiet_s = 0;
  std::string line;
  while (!o.count || n < *o.count) {
    std::optional<client::Record> r;
    try {
      r = conn.next_record(kPollSliceMs, line);
    } catch (const client::StreamEnded& e) {
      // The daemon ended the stream in order (its replay ended, or it was stopped): the
      // normal end of a watch without --count.
      if (!o.count) return;
      throw std::runtime_error(fmt::format("{} after {} of {} records", e.what(), n, *o.count));
    } catch (const client::ConnectionLost& e) {
      throw WatchConnectionLost(
          o.count ? fmt::format("{} after {} of {} records", e.what(), n, *o.count)
                  : fmt::format("{} after {} records", e.what(), n));
    }
    if (!r) {
      quiet_s += kPollSliceMs / 1000.0;
      if (o.timeout_s > 0 && quiet_s >= o.timeout_s)
        throw std::runtime_error(fmt::format(
            "no record from quatd for {} s (is the source delivering? see quatctl status)",
            o.timeout_s));
      continue;
    }
    quiet_s = 0;
    if (o.json)
      fmt::print("{}\n", line);
    else
      fmt::print("{}\n", record_line(*r, print));
    std::fflush(stdout);
    ++n;
  }
}

}  // namespace

void add_watch_command(CLI::App& app) {
  auto o = std::make_shared<WatchCliOptions>();
  auto* c = app.add_subcommand("watch", "print the orientation stream of a running quatd");
  c->footer(
      "Columns: seq (sample counter), t_s (source time, s), the values of the format, the\n"
      "--extras, flags (docs/protocol.md: states such as attitude_valid, heading_valid,\n"
      "mag_disturbed, mode_6d; events such as accel_rejected, saturated, after_gap; '-' when\n"
      "none). Without --count, watch runs until interrupted or until quatd ends the stream.\n"
      "Exit status: 0 the records of --count printed, or quatd ended the stream in order (its\n"
      "replay ended, it was stopped); 3 the connection was lost without that end (quatd died,\n"
      "was killed or dropped this client); 2 bad usage; 1 cannot connect, daemon error,\n"
      "--timeout, or the stream ended before --count records.");
  add_address_options(*c, o->address);
  c->add_option("--format", o->format,
                "quaternion (w x y z), matrix (R row-major), euler "
                "(yaw pitch roll, Z-Y-X) or raw (the samples)")
      ->default_str("quaternion");
  c->add_option("--rate", o->rate_hz,
                "at most HZ records per second of sample time; 0: every "
                "sample")
      ->default_str("0");
  c->add_option("--count", o->count, "stop after N records");
  c->add_option("--frame", o->frame,
                "earth frame ENU, NED or NWU (default: the daemon's "
                "output.frame)");
  c->add_option("--body", o->body, "body axes FLU or FRD (default: the daemon's output.body)");
  c->add_option("--extras", o->extras,
                "values beside the orientation, comma separated: rate (body rates), lin_acc "
                "(gravity-free acceleration, body), lin_acc_earth (the same, earth frame), utc "
                "(wall-clock time of the measurement), latency (measurement to publication)");
  c->add_flag("--deg", o->degrees, "euler angles in degrees and gyro rates in deg/s");
  c->add_flag("--json", o->json, "one JSON record per line, as the daemon sent it");
  c->add_option("--timeout", o->timeout_s,
                "fail when no record arrives for S seconds; 0: wait "
                "forever")
      ->default_str("0");
  c->callback([o] { run_watch(*o); });
}

}  // namespace quatd::quatctl
