// SPDX-License-Identifier: MIT
// quatctl read-serial URI: runs a serial source (the daemon's own SerialSource) in the
// foreground and writes what it delivers as a log (docs/log-format.md), then the source's counters
// on stderr. For checking a device, a cable or an emulator without starting the daemon.
#include <poll.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "quatd/drivers/clock.hpp"
#include "quatd/drivers/serial/serial_source.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/writer.hpp"

namespace quatd::quatctl {
namespace {

struct ReadOptions {
  std::string uri;
  std::string output = "-";
  std::size_t count = 0;
  double seconds = 0.0;
};

void run_read_serial(const ReadOptions& o) {
  const auto uri = drivers::SourceUri::parse(o.uri);
  if (uri.scheme != "serial") {
    throw UsageError(fmt::format("'{}': read-serial takes a serial: URI", o.uri));
  }
  if (o.seconds < 0.0) throw UsageError("--seconds must be >= 0");
  auto logger = std::make_shared<spdlog::logger>("drivers.serial",
                                                 std::make_shared<spdlog::sinks::stderr_sink_mt>());
  const drivers::MonotonicClock clock;
  auto source = drivers::make_serial_source(uri, clock, logger);

  recording::Header header;
  header.comments.push_back("source=quatctl read-serial " + o.uri);
  header.columns = {"t", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my", "mz", "temp"};
  recording::Writer writer(o.output, header);

  const std::int64_t start = clock.now_ns();
  const std::int64_t end =
      o.seconds > 0.0 ? start + static_cast<std::int64_t>(o.seconds * 1e9) : INT64_MAX;
  std::size_t written = 0;
  std::vector<drivers::Sample> samples;
  while (clock.now_ns() < end && (o.count == 0 || written < o.count)) {
    samples.clear();
    const auto next = source->step(clock.now_ns(), samples);
    for (const auto& s : samples) {
      if (o.count && written == o.count) break;
      writer.cell(static_cast<double>(s.t_ns - start) * 1e-9);
      for (const auto& v : {s.gyro, s.accel}) {
        writer.cell(v.x);
        writer.cell(v.y);
        writer.cell(v.z);
      }
      if (s.mag) {
        writer.cell(s.mag->x);
        writer.cell(s.mag->y);
        writer.cell(s.mag->z);
      } else {
        for (int i = 0; i < 3; ++i)
          writer.empty_cell();
      }
      if (s.temp_c) {
        writer.cell(*s.temp_c);
      } else {
        writer.empty_cell();
      }
      writer.end_row();
      ++written;
    }
    if (!next) break;
    // Wait for data or the source's deadline, but never past --seconds.
    const std::int64_t wake = std::min(*next, end);
    const auto wait_ms = std::max<std::int64_t>(0, (wake - clock.now_ns() + 999'999) / 1'000'000);
    pollfd p{source->poll_fd(), POLLIN, 0};
    ::poll(&p, p.fd >= 0 ? 1 : 0, static_cast<int>(std::min<std::int64_t>(wait_ms, 1000)));
  }
  std::string counters;
  for (const auto& c : source->counters()) {
    if (c.value) counters += fmt::format(" {}={}", c.name, c.value);
  }
  // Nothing decoded is a failure, not an empty log: usually the wrong protocol= or baud=, or
  // a device that sends nothing. The writer is not closed, so no output file is left.
  if (written == 0) {
    throw std::runtime_error(fmt::format(
        "no sample decoded from {} ({}; counters:{}); check the protocol= and baud= options",
        source->describe(), drivers::to_string(source->state()),
        counters.empty() ? " none" : counters));
  }
  writer.close();
  fmt::print(stderr, "read-serial: {} samples from {} ({});{}\n", written, source->describe(),
             drivers::to_string(source->state()), counters);
}

}  // namespace

void add_read_serial_command(CLI::App& app) {
  auto opts = std::make_shared<ReadOptions>();
  auto* cmd = app.add_subcommand("read-serial",
                                 "read a serial IMU (serial: URI) and write its samples as a log");
  cmd->add_option("uri", opts->uri, "e.g. 'serial:/dev/ttyUSB0?protocol=witmotion'")->required();
  cmd->add_option("-o,--output", opts->output, "output log (default '-': standard output)");
  cmd->add_option("--count", opts->count, "stop after this many samples (default 0: no limit)");
  cmd->add_option("--seconds", opts->seconds, "stop after this long (default 0: no limit)");
  cmd->callback([opts] { run_read_serial(*opts); });
}

}  // namespace quatd::quatctl
