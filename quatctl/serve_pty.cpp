// SPDX-License-Identifier: MIT
// quatctl serve-pty LOG --protocol P: emulates a serial IMU. Opens a pseudo-terminal, prints
// the slave path as the first output line, then writes LOG encoded in protocol P at the log's
// timing. Like a real device it streams whether or not anyone listens: while no reader has the
// slave open (the master polls POLLHUP) samples are not written but counted as unread, so a
// reader that (re)opens the port gets current data, not a stale buffer; a reader that
// disconnects never ends the stream.
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdlib.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "pacing.hpp"
#include "quatd/drivers/protocols/protocol_table.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::quatctl {
namespace {

struct ServeOptions {
  std::string log;
  std::string protocol;
  double speed = 1.0;
  bool loop = false;
  std::string link;
  double mag_ut_per_lsb = 0.01;
  int batch = 1;
};

class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  [[nodiscard]] int get() const { return fd_; }

 private:
  int fd_;
};

[[noreturn]] void fail(const std::string& what) {
  throw std::system_error(errno, std::generic_category(), what);
}

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// SIGINT, SIGTERM and SIGHUP end the stream the way its end does (the --link symlink removed,
// the counts printed, exit 0) instead of killing the process with the link left dangling.
// They are blocked and taken with sigtimedwait(), which also serves as the pacing sleep, so a
// signal is seen at once even during a long wait between rows.
class PtyStopSignals {
 public:
  PtyStopSignals() {
    sigemptyset(&set_);
    for (const int sig : {SIGINT, SIGTERM, SIGHUP})
      sigaddset(&set_, sig);
    pthread_sigmask(SIG_BLOCK, &set_, &old_);
  }
  ~PtyStopSignals() {
    // A signal that came after the last check is taken too: unblocked, it would kill.
    const timespec zero{};
    while (sigtimedwait(&set_, nullptr, &zero) > 0) {
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  PtyStopSignals(const PtyStopSignals&) = delete;
  PtyStopSignals& operator=(const PtyStopSignals&) = delete;

  bool stopped() {
    const timespec zero{};
    if (!stop_ && sigtimedwait(&set_, nullptr, &zero) > 0) stop_ = true;
    return stop_;
  }
  /// Sleeps until t_ns (CLOCK_MONOTONIC) or a stop signal, whichever comes first.
  void sleep_until(std::int64_t t_ns) {
    while (!stop_) {
      const std::int64_t left = t_ns - monotonic_ns();
      if (left <= 0) return;
      const timespec rel{static_cast<time_t>(left / 1'000'000'000),
                         static_cast<long>(left % 1'000'000'000)};
      if (sigtimedwait(&set_, nullptr, &rel) > 0) stop_ = true;
    }
  }

 private:
  sigset_t set_{};
  sigset_t old_{};
  bool stop_ = false;
};

// The --link symlink goes when serve-pty does, by an error too.
class RemoveOnExit {
 public:
  explicit RemoveOnExit(std::string path) : path_(std::move(path)) {}
  ~RemoveOnExit() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  RemoveOnExit(const RemoveOnExit&) = delete;
  RemoveOnExit& operator=(const RemoveOnExit&) = delete;

 private:
  std::string path_;
};

struct Counts {
  std::uint64_t samples = 0;
  std::uint64_t dropped = 0;  // a reader was there but did not keep up
  std::uint64_t unread = 0;   // nobody had the port open
  std::uint64_t bytes = 0;
};

// Writes one message whole or not at all, so a full buffer never leaves half a frame.
void send(int master, const std::vector<std::uint8_t>& b, bool wait, Counts& c,
          PtyStopSignals& stop) {
  if (b.empty()) return;
  for (;;) {
    if (stop.stopped()) return;
    pollfd hup{master, POLLOUT, 0};
    ::poll(&hup, 1, 0);
    if (hup.revents & POLLHUP) {
      if (!wait) {
        ++c.unread;
        return;
      }
      stop.sleep_until(monotonic_ns() + 10'000'000);  // --speed 0 waits for a reader
      continue;
    }
    const ssize_t n = ::write(master, b.data(), b.size());
    if (n == static_cast<ssize_t>(b.size())) {
      c.bytes += b.size();
      return;
    }
    if (n > 0) {  // a partial write: finish it, the reader is taking data
      std::size_t done = static_cast<std::size_t>(n);
      while (done < b.size()) {
        pollfd p{master, POLLOUT, 0};
        ::poll(&p, 1, 100);
        const ssize_t m = ::write(master, b.data() + done, b.size() - done);
        if (m > 0) done += static_cast<std::size_t>(m);
        if (m < 0 && errno != EAGAIN && errno != EINTR) break;
      }
      c.bytes += done;
      return;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR && errno != EIO) fail("write to pty master");
    if (!wait) {
      ++c.dropped;
      return;
    }
    pollfd p{master, POLLOUT, 0};
    ::poll(&p, 1, 1000);
  }
}

void run_serve_pty(const ServeOptions& o) {
  const auto* proto = drivers::protocols::find_protocol(o.protocol);
  if (!proto) {
    throw UsageError(fmt::format("--protocol '{}': not one of {}", o.protocol,
                                 drivers::protocols::protocol_names()));
  }
  if (!(o.speed >= 0.0)) throw UsageError(fmt::format("--speed {}: must be >= 0", o.speed));

  // Open the log first so that a bad file fails before anything is printed.
  auto reader = std::make_unique<recording::Reader>(o.log);
  drivers::protocols::ProtocolOptions popts;
  popts.mag_ut_per_lsb = o.mag_ut_per_lsb;
  if (o.batch < 1 || o.batch > 64) throw UsageError(fmt::format("--batch {}: 1..64", o.batch));
  popts.imuf_batch = o.batch;
  if (auto r = reader->header().meta("rate_hz")) popts.nominal_rate_hz = std::atof(r->c_str());
  auto encoder = proto->make_encoder(popts);

  const Fd master(posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (master.get() < 0) fail("posix_openpt");
  if (grantpt(master.get()) != 0 || unlockpt(master.get()) != 0) fail("grantpt/unlockpt");
  const char* name = ptsname(master.get());
  if (!name) fail("ptsname");
  const std::string slave_path = name;
  {
    // Raw mode is a property of the pty and outlives this descriptor; closing it also makes
    // the master report POLLHUP until a reader opens the slave.
    const Fd slave(::open(slave_path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC));
    if (slave.get() < 0) fail("open " + slave_path);
    termios t{};
    if (tcgetattr(slave.get(), &t) != 0) fail("tcgetattr " + slave_path);
    cfmakeraw(&t);
    if (tcsetattr(slave.get(), TCSANOW, &t) != 0) fail("tcsetattr " + slave_path);
  }
  // Before the path is published: whoever reads it may signal at once.
  PtyStopSignals stop;
  std::optional<RemoveOnExit> link;
  if (!o.link.empty()) {
    const std::string tmp = o.link + ".tmp";
    std::filesystem::remove(tmp);
    std::filesystem::create_symlink(slave_path, tmp);
    std::filesystem::rename(tmp, o.link);
    link.emplace(o.link);
  }
  fmt::print("{}\n", slave_path);
  std::fflush(stdout);

  Counts c;
  const bool wait = o.speed == 0.0;
  const std::int64_t describe_every_ns = 1'000'000'000;
  std::int64_t loop_offset_ns = 0;
  std::optional<Pacer> pacer;
  std::int64_t next_describe_ns = 0;
  while (!stop.stopped()) {
    const recording::ImuColumns cols(reader->header(), reader->path());
    std::int64_t first_ns = 0, last_ns = 0, rows = 0;
    std::vector<std::uint8_t> bytes;
    while (const auto* row = reader->next()) {
      if (stop.stopped()) break;
      const auto r = cols.record(*row);
      const std::int64_t t_ns = recording::seconds_to_ns(r.t_s);
      if (rows++ == 0) first_ns = t_ns;
      last_ns = t_ns;
      drivers::protocols::DeviceSample s;
      s.t_dev_ns = t_ns + loop_offset_ns;
      s.gyro = r.gyro;
      s.accel = r.accel;
      s.mag = r.mag;
      s.temp_c = r.temp_c;
      if (!pacer) {
        pacer.emplace(monotonic_ns(), *s.t_dev_ns, o.speed > 0.0 ? o.speed : 1.0);
        next_describe_ns = *s.t_dev_ns;
      }
      if (!wait) stop.sleep_until(pacer->due_ns(*s.t_dev_ns));
      if (*s.t_dev_ns >= next_describe_ns) {
        send(master.get(), encoder->describe(), wait, c, stop);
        next_describe_ns = *s.t_dev_ns + describe_every_ns;
      }
      bytes.clear();
      encoder->encode(s, bytes);
      send(master.get(), bytes, wait, c, stop);
      ++c.samples;
    }
    bytes.clear();
    encoder->flush(bytes);
    send(master.get(), bytes, wait, c, stop);
    if (!o.loop || rows == 0) break;
    loop_offset_ns += loop_span_ns(first_ns, last_ns, rows);
    reader = std::make_unique<recording::Reader>(o.log);
  }
  // Give a connected reader a moment to drain the pty before it goes away.
  pollfd hup{master.get(), POLLOUT, 0};
  if (::poll(&hup, 1, 0) >= 0 && !(hup.revents & POLLHUP)) ::usleep(300'000);
  link.reset();
  fmt::print(stderr,
             "serve-pty: {} samples as {}: {} bytes written, {} unread (no reader), {} dropped "
             "(reader too slow)\n",
             c.samples, o.protocol, c.bytes, c.unread, c.dropped);
}

}  // namespace

void add_serve_pty_command(CLI::App& app) {
  auto opts = std::make_shared<ServeOptions>();
  auto* cmd = app.add_subcommand(
      "serve-pty", "emulate a serial IMU: stream a log over a pseudo-terminal (path on line 1)");
  cmd->add_option("log", opts->log, "log to stream (CSV, docs/log-format.md)")->required();
  cmd->add_option("--protocol", opts->protocol, drivers::protocols::protocol_names())->required();
  cmd->add_option("--speed", opts->speed,
                  "replay speed factor (default 1 = as recorded; 0 = as fast as the reader "
                  "takes the data)");
  cmd->add_flag("--loop", opts->loop, "start again at the end (device time keeps increasing)");
  cmd->add_option("--link", opts->link,
                  "also publish the pty as this symlink (re-pointed atomically; removed at exit)");
  cmd->add_option("--mag-ut-per-lsb", opts->mag_ut_per_lsb,
                  "witmotion: magnetometer µT per count (default 0.01)");
  cmd->add_option("--batch", opts->batch,
                  "imuf: samples per BATCH message, like a device reading its FIFO (default 1: "
                  "one SAMPLE message each)");
  cmd->callback([opts] { run_serve_pty(*opts); });
}

}  // namespace quatd::quatctl
