// SPDX-License-Identifier: MIT
// quatctl record OUT.csv [--socket PATH] [--count N | --duration S]: the raw samples a running
// quatd reads, written in the log format (docs/log-format.md). The stream is taken in the binary
// encoding so times stay exact integer nanoseconds; SIGINT and SIGTERM end the recording
// cleanly (through a signalfd, so the file is always closed properly).
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "daemon_client.hpp"
#include "quatd/client/binary_frame.hpp"
#include "quatd/client/connection.hpp"
#include "quatd/client/record.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/writer.hpp"

namespace quatd::quatctl {
namespace {

constexpr int kTimeoutMs = 5000;

struct RecordOptions {
  std::string output;
  DaemonAddress address;
  std::optional<std::uint64_t> count;
  std::optional<double> duration_s;
  bool quiet = false;
};

/// Blocks SIGINT/SIGTERM for the recording and reads them from a descriptor instead.
class RecordStopSignals {
 public:
  RecordStopSignals() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    sigprocmask(SIG_BLOCK, &set_, &old_);
    fd_ = ::signalfd(-1, &set_, SFD_NONBLOCK | SFD_CLOEXEC);
  }
  ~RecordStopSignals() {
    if (fd_ >= 0) ::close(fd_);
    sigprocmask(SIG_SETMASK, &old_, nullptr);
  }
  RecordStopSignals(const RecordStopSignals&) = delete;
  RecordStopSignals& operator=(const RecordStopSignals&) = delete;
  bool raised() {
    signalfd_siginfo si{};
    return fd_ >= 0 && ::read(fd_, &si, sizeof(si)) == static_cast<ssize_t>(sizeof(si));
  }

 private:
  sigset_t set_{};
  sigset_t old_{};
  int fd_ = -1;
};

void run_record(const RecordOptions& o) {
  if (o.count && o.duration_s) throw UsageError("--count and --duration exclude each other");
  if (o.duration_s && !(*o.duration_s > 0.0)) throw UsageError("--duration must be > 0 s");
  RecordStopSignals stop;
  std::string greeting_line;
  auto conn = connect_to_daemon(o.address, &greeting_line);
  const auto greeting = nlohmann::json::parse(greeting_line);
  const auto status = nlohmann::json::parse(
      conn.request(R"({"cmd":"status"})", "STATUS", kTimeoutMs), nullptr, false);

  recording::Header header;
  header.comments.push_back(fmt::format("source=quatctl record from quatd {} at {}",
                                        greeting.value("release", "?"),
                                        o.address.tcp.empty() ? o.address.socket : o.address.tcp));
  if (!status.is_discarded() && status.contains("source"))
    header.comments.push_back(
        fmt::format("device={}", status["source"].value("description", std::string("?"))));
  // The drivers' per-sample events and the wall-clock instant ride along (docs/log-format.md):
  // a column a reader does not know is kept by tools that copy and ignored by fusion.
  header.columns = {"t",
                    "gx",
                    "gy",
                    "gz",
                    "ax",
                    "ay",
                    "az",
                    "mx",
                    "my",
                    "mz",
                    "saturated",
                    "after_gap",
                    "time_estimated",
                    "utc"};
  recording::Writer writer(o.output, header);

  conn.request(watch_text({{"cmd", "watch"},
                           {"format", "raw"},
                           {"encoding", "binary"},
                           {"extras", nlohmann::json::array({"utc"})}},
                          o.address),
               "WATCH", kTimeoutMs);
  std::uint64_t rows = 0;
  std::optional<std::int64_t> first_t;
  std::uint64_t gaps = 0;
  std::optional<std::uint64_t> last_seq;
  for (;;) {
    if (o.count && rows >= *o.count) break;
    if (stop.raised()) break;
    const client::Message m = conn.read(200);
    if (m.kind == client::Message::Kind::kClosed) break;    // the daemon ended (replay done)
    if (m.kind != client::Message::Kind::kFrame) continue;  // timeout, or a JSON line
    const auto f =
        client::decode_frame({reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()});
    if (!f || f->format != client::FrameFormat::kRaw) continue;
    if (!first_t) first_t = f->t_ns;
    if (o.duration_s && static_cast<double>(f->t_ns - *first_t) * 1e-9 >= *o.duration_s) break;
    if (last_seq && f->seq != *last_seq + 1) ++gaps;
    last_seq = f->seq;
    writer.cell(recording::ns_to_seconds(f->t_ns));
    for (std::size_t i = 0; i < 6; ++i)
      writer.cell(f->values[i]);
    if (std::isnan(f->values[6])) {
      for (int i = 0; i < 3; ++i)
        writer.empty_cell();
    } else {
      for (std::size_t i = 6; i < 9; ++i)
        writer.cell(f->values[i]);
    }
    for (const auto flag :
         {client::kFlagSaturated, client::kFlagAfterGap, client::kFlagTimeEstimated})
      writer.cell(std::string_view((f->flags & flag) != 0 ? "1" : "0"));
    const client::Record rec = client::to_record(*f);
    if (const auto utc = rec.extra(client::Extra::kUtc); !utc.empty() && !std::isnan(utc[0])) {
      writer.cell(utc[0]);
    } else {
      writer.empty_cell();
    }
    writer.end_row();
    // Flushing every few rows puts the data on disk as it comes and reports a full disk
    // within moments rather than when the writer's large buffer fills.
    if (++rows % 256 == 0) writer.flush();
  }
  writer.close();
  if (!o.quiet) {
    fmt::print(
        stderr, "recorded {} samples to {}{}\n", rows, o.output,
        gaps ? fmt::format(" ({} gaps: the daemon dropped records for this client)", gaps) : "");
  }
}

}  // namespace

void add_record_command(CLI::App& app) {
  auto opts = std::make_shared<RecordOptions>();
  auto* cmd = app.add_subcommand("record", "record the raw samples a running quatd reads");
  cmd->add_option("output", opts->output, "output log (CSV, docs/log-format.md; '-' for stdout)")
      ->required();
  add_address_options(*cmd, opts->address);
  cmd->add_option("--count", opts->count, "stop after N samples");
  cmd->add_option("--duration", opts->duration_s, "stop after S seconds of sample time");
  cmd->add_flag("-q,--quiet", opts->quiet, "print no summary");
  cmd->callback([opts] { run_record(*opts); });
}

}  // namespace quatd::quatctl
