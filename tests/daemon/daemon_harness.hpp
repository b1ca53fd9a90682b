// SPDX-License-Identifier: MIT
// A Daemon running on its own thread with a scripted source and a recording notifier, for
// tests of the loop and the protocol without systemd or device files.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include "../recording/temp_file.hpp"
#include "quatd/client/connection.hpp"
#include "quatd/daemon/daemon.hpp"

namespace quatd::testing {

/// Delivers `samples` in batches of `batch` as fast as it is stepped (like a replay at
/// speed 0), then either ends or goes quiet.
class ScriptedSource final : public drivers::Source {
 public:
  /// With a `gate`, only samples with index < *gate are delivered (the test moves it).
  ScriptedSource(std::vector<drivers::Sample> samples, std::size_t batch, bool end,
                 const std::atomic<std::size_t>* gate = nullptr)
      : samples_(std::move(samples)), batch_(batch), end_(end), gate_(gate) {}
  [[nodiscard]] std::string describe() const override { return "scripted test source"; }
  std::optional<std::int64_t> step(std::int64_t now_ns,
                                   std::vector<drivers::Sample>& out) override {
    if (pos_ == samples_.size()) {
      if (end_) {
        state_ = drivers::SourceState::kEnded;
        return std::nullopt;
      }
      return now_ns + 1'000'000'000;  // quiet: nothing more, ever
    }
    state_ = drivers::SourceState::kStreaming;
    const std::size_t limit = gate_ ? std::min(samples_.size(), gate_->load()) : samples_.size();
    if (pos_ >= limit) return now_ns + 1'000'000;
    for (std::size_t i = 0; i < batch_ && pos_ < limit; ++i)
      out.push_back(samples_[pos_++]);
    return now_ns;
  }
  [[nodiscard]] drivers::SourceState state() const noexcept override { return state_; }
  [[nodiscard]] std::vector<drivers::Counter> counters() const override {
    return {{"samples", pos_}, {"bad_frames", 3}};
  }

 private:
  std::vector<drivers::Sample> samples_;
  std::size_t batch_;
  bool end_;
  const std::atomic<std::size_t>* gate_;
  std::size_t pos_ = 0;
  drivers::SourceState state_ = drivers::SourceState::kStarting;
};

/// A level IMU turning slowly about z, `n` samples at `rate_hz`, with a magnetometer.
inline std::vector<drivers::Sample> turning_samples(std::size_t n, double rate_hz = 1000.0) {
  std::vector<drivers::Sample> v;
  for (std::size_t i = 0; i < n; ++i) {
    drivers::Sample s;
    s.t_ns = 1'000'000'000 + static_cast<std::int64_t>(static_cast<double>(i) * 1e9 / rate_hz);
    s.gyro = {0.001, -0.002, 0.3};
    s.accel = {0.05, -0.02, 9.81};
    const double a = 0.3 * static_cast<double>(i) / rate_hz;
    s.mag = fusion::Vec3{20.0 * std::sin(a), 20.0 * std::cos(a), -40.0};
    v.push_back(s);
  }
  return v;
}

class RecordingNotifier final : public daemon::Notifier {
 public:
  explicit RecordingNotifier(std::optional<std::int64_t> watchdog_ns = std::nullopt)
      : watchdog_ns_(watchdog_ns) {}
  void notify(std::string_view state) override {
    std::lock_guard lock(mu_);
    messages_.emplace_back(state);
  }
  [[nodiscard]] std::optional<std::int64_t> watchdog_period_ns() const override {
    return watchdog_ns_;
  }
  [[nodiscard]] std::vector<std::string> messages() const {
    std::lock_guard lock(mu_);
    return messages_;
  }
  [[nodiscard]] std::size_t count_starting(std::string_view prefix) const {
    std::lock_guard lock(mu_);
    std::size_t n = 0;
    for (const auto& m : messages_)
      n += m.rfind(prefix, 0) == 0 ? 1 : 0;
    return n;
  }

 private:
  std::optional<std::int64_t> watchdog_ns_;
  mutable std::mutex mu_;
  std::vector<std::string> messages_;
};

/// A TCP port on 127.0.0.1 that was free a moment ago.
inline int free_tcp_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

inline daemon::Config test_config(const TempDir& dir) {
  daemon::Config c;
  c.sources.push_back({"imu0", "scripted:", {}, {}, {}, {}, {}});
  c.socket_path = dir.file("quatd.sock");
  c.queue.max_records = 0;
  c.queue.max_bytes = 64u << 20;
  c.drain_timeout_s = 3.0;
  return c;
}

class RunningDaemon {
 public:
  RunningDaemon(daemon::Config config, std::unique_ptr<drivers::Source> source,
                std::optional<std::int64_t> watchdog_ns = std::nullopt,
                std::vector<daemon::TriggerLine> triggers = {})
      : RunningDaemon(std::move(config), one_source(std::move(source)), watchdog_ns,
                      std::move(triggers)) {}
  /// Several sources, named and numbered as given (config.sources should match them).
  RunningDaemon(daemon::Config config, std::vector<daemon::SourceParts> sources,
                std::optional<std::int64_t> watchdog_ns = std::nullopt,
                std::vector<daemon::TriggerLine> triggers = {})
      : notifier_(watchdog_ns), socket_path_(config.socket_path) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log_);
    daemon::DaemonParts parts;
    parts.config = std::move(config);
    parts.sources = std::move(sources);
    parts.triggers = std::move(triggers);
    parts.clock = &clock_;
    parts.notifier = &notifier_;
    parts.log = std::make_shared<spdlog::logger>("daemon", sink);
    parts.release = "9.8.7";
    parts.handle_signals = false;
    daemon_ = std::make_unique<daemon::Daemon>(std::move(parts));
    thread_ = std::thread([this] {
      try {
        exit_code_ = daemon_->run();
      } catch (const std::exception& e) {
        error_ = e.what();
        exit_code_ = 1;
      }
    });
  }
  ~RunningDaemon() { stop(); }

  /// Requests a stop and waits for run() to return; returns its exit status.
  int stop() {
    if (thread_.joinable()) {
      daemon_->request_stop();
      thread_.join();
    }
    return exit_code_;
  }
  /// Waits for run() to return by itself (bounded); returns its status or -1 on timeout.
  int wait(double timeout_s) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < until) {
      if (exit_code_ != -1) {
        thread_.join();
        return exit_code_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return -1;
  }

  static std::vector<daemon::SourceParts> one_source(std::unique_ptr<drivers::Source> source) {
    std::vector<daemon::SourceParts> v;
    v.push_back({"imu0", std::move(source), {}});
    return v;
  }

  client::Connection connect() { return client::Connection::connect_unix(socket_path_); }
  RecordingNotifier& notifier() { return notifier_; }
  std::string log() const { return log_.str(); }
  const std::string& error() const { return error_; }

 private:
  drivers::MonotonicClock clock_;
  RecordingNotifier notifier_;
  std::ostringstream log_;
  std::string socket_path_;
  std::unique_ptr<daemon::Daemon> daemon_;
  std::thread thread_;
  std::atomic<int> exit_code_{-1};
  std::string error_;
};

}  // namespace quatd::testing
