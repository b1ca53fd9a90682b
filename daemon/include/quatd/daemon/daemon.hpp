// SPDX-License-Identifier: MIT
// Daemon: one epoll loop that owns the sources, their pipelines and the publisher. Each source
// is stepped when its fd is readable or its deadline (its own timerfd) has come; signals arrive
// through a signalfd; a housekeeping timer measures the input rates, detects a quiet source
// (stale), restarts failed sources (several only), pings the watchdog while samples flow and
// drives the drain at exit.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <spdlog/logger.h>

#include "quatd/daemon/bias_store.hpp"
#include "quatd/daemon/config.hpp"
#include "quatd/daemon/deadline_timer.hpp"
#include "quatd/daemon/event_loop.hpp"
#include "quatd/daemon/notifier.hpp"
#include "quatd/daemon/pipeline.hpp"
#include "quatd/daemon/publisher.hpp"
#include "quatd/daemon/redundancy.hpp"
#include "quatd/daemon/time_keeping.hpp"
#include "quatd/daemon/triggers.hpp"
#include "quatd/drivers/clock.hpp"
#include "quatd/drivers/data_ready_line.hpp"
#include "quatd/drivers/retry_backoff.hpp"
#include "quatd/drivers/source.hpp"

namespace quatd::daemon {

/// A trigger line, opened (config.triggers[i] names it).
struct TriggerLine {
  std::string name;
  std::unique_ptr<drivers::DataReadyLine> line;  ///< its rising edges, CLOCK_MONOTONIC
};

/// One source, opened: config.sources[i] (when present) describes DaemonParts::sources[i].
struct SourceParts {
  std::string name;  ///< as config.sources[i].name; clients choose by it
  std::unique_ptr<drivers::Source> source;
  /// Makes the source again: when it is started late (--wait-clients), so that its pacing
  /// starts when the clients are there, and when it failed beside others; empty: keep `source`
  /// (and a failed one stays failed).
  std::function<std::unique_ptr<drivers::Source>()> remake;
};

/// With several sources, a failed one is made again after kRestartMin, doubling to kRestartMax,
/// and given up after kMaxRestarts attempts in a row that deliver no sample.
inline constexpr std::int64_t kRestartMinNs = 250'000'000;
inline constexpr std::int64_t kRestartMaxNs = 4'000'000'000;
inline constexpr unsigned kMaxRestarts = 4;

/// One source's part of the loop: its driver, filter, validity, history and counters.
struct SourceChannel {
  SourceChannel(SourceParts parts, const Calibration& calibration, const fusion::Params& params)
      : name(std::move(parts.name)),
        source(std::move(parts.source)),
        remake(std::move(parts.remake)),
        pipeline(calibration, params) {}

  std::string name;
  std::size_t index = 0;                    ///< its number: DaemonParts::sources' order
  std::unique_ptr<drivers::Source> source;  ///< null while a restart waits
  std::function<std::unique_ptr<drivers::Source>()> remake;
  Pipeline pipeline;
  History history;          ///< the last seconds of its snapshots, for `get`
  DeadlineTimer timer;      ///< the source's deadline
  int fd = -1;              ///< the source's poll_fd() in the loop, -1 none
  std::string description;  ///< describe() of the source last made

  bool ended = false;     ///< no more steps: ended, failed, or waiting for its restart
  bool given_up = false;  ///< failed for good (one source: at its first failure)
  std::string failure;    ///< why it last failed; "" none
  std::uint64_t restarts = 0;
  unsigned failures_in_row = 0;  ///< restarts since the last sample
  drivers::RetryBackoff backoff{kRestartMinNs, kRestartMaxNs};
  std::optional<std::int64_t> restart_at_ns;

  bool ready = false;                                              ///< has delivered a sample
  bool was_stale = false;                                          ///< the stale warning was logged
  std::int64_t last_sample_ns = 0;                                 ///< host time of its last sample
  std::deque<std::pair<std::int64_t, std::uint64_t>> rate_window;  ///< (host ns, samples)
  std::vector<Snapshot> snapshots;                                 ///< a batch after the pipeline
  /// Snapshots held for the coalescing window (daemon.coalesce_us), oldest first, and when the
  /// first of them was made; flush_timer ends the window.
  std::vector<Snapshot> unsent;
  std::int64_t unsent_since_ns = 0;
  DeadlineTimer flush_timer;
  LatencyWindow latency;
  std::uint16_t state_flags = 0;  ///< the state bits of its previous snapshot

  [[nodiscard]] double input_rate_hz() const;
};

struct DaemonParts {
  Config config;
  /// Every source, in config.sources' order; the first is the clients' default.
  std::vector<SourceParts> sources;
  /// External trigger lines (trigger.lines), opened by the caller so that tests pass fakes.
  std::vector<TriggerLine> triggers;
  const drivers::Clock* clock = nullptr;  ///< CLOCK_MONOTONIC time line (timerfds use it too)
  Notifier* notifier = nullptr;
  ActivatedSockets sockets;  ///< from systemd; empty when the daemon makes its own
  std::shared_ptr<spdlog::logger> log;
  std::shared_ptr<spdlog::logger> publisher_log;
  /// Builds the configuration afresh for SIGHUP (throws ConfigError); empty: no reload.
  std::function<Config()> reload;
  std::string release = "0.0.0";
  /// Handle SIGTERM, SIGINT, SIGHUP through a signalfd (the caller has blocked them).
  bool handle_signals = true;
};

class Daemon final : public PublisherHost {
 public:
  /// Opens the listening sockets; throws RuntimeError (socket in use, bind failure).
  explicit Daemon(DaemonParts parts);
  ~Daemon() override;

  /// Runs until every source has ended and clients are drained, or a stop is requested.
  /// Returns the exit status: 0, or 1 when a source failed for good (Source::failure(); with
  /// several sources, after kMaxRestarts restarts) or a gyro bias could not be saved; throws
  /// RuntimeError for a failure that stops the daemon.
  int run();
  /// Asks run() to drain and return, as SIGTERM does; safe from any thread.
  void request_stop() noexcept;
  /// Re-reads the configuration, as SIGHUP does (loop thread only).
  void reload();

  // PublisherHost
  [[nodiscard]] nlohmann::json status() const override;
  /// STATUS "calibration": the file in force (null for none or inline keys), whether any
  /// correction is applied, and the file's [calibration.quality] table.
  [[nodiscard]] nlohmann::json heading_status() const;
  [[nodiscard]] nlohmann::json calibration_status() const;
  /// STATUS "events", "validity", "time" and "latency" (docs/protocol.md "status").
  [[nodiscard]] nlohmann::json events_status() const;
  [[nodiscard]] nlohmann::json validity_status() const;
  [[nodiscard]] nlohmann::json time_status() const;
  [[nodiscard]] nlohmann::json latency_status() const;
  [[nodiscard]] const std::optional<Snapshot>& current(std::size_t source) const override {
    return is_redundant(source) ? redundant_->current : channels_[source]->pipeline.last();
  }
  [[nodiscard]] const History& history(std::size_t source) const override {
    return is_redundant(source) ? redundant_->history : channels_[source]->history;
  }
  [[nodiscard]] bool stale(std::size_t source) const override;
  [[nodiscard]] tl::expected<std::size_t, std::string> find_source(
      std::string_view name) const override;
  std::optional<std::string> control(const Command& command, std::size_t source) override;
  void on_watch() override;
  [[nodiscard]] std::int64_t now_ns() const override { return parts_.clock->now_ns(); }

 private:
  void open_listeners();
  /// Where source `i` keeps its learnt state, and the prefix of the log lines about it.
  struct StateFile {
    std::string path;
    std::string who;
  };
  /// nullopt when the source keeps no state (no state file configured for it).
  [[nodiscard]] std::optional<StateFile> state_file(const SourceChannel& ch, std::size_t i) const;
  void load_bias(SourceChannel& ch, std::size_t i);
  void start_sources();
  void step_source(SourceChannel& ch);
  /// The source of `ch` stopped (nullopt from step(), or a throw): ended, restarted later or
  /// given up, and the drain begun when no source is left.
  void on_source_end(SourceChannel& ch, const std::string& failure);
  /// Makes a failed source again once its backoff has passed (housekeeping).
  void restart_due(SourceChannel& ch, std::int64_t now);
  void arm_source_timer(SourceChannel& ch, std::int64_t at_ns);
  /// Hands the step's snapshots to the publisher, or holds them for the coalescing window.
  void send_or_hold(SourceChannel& ch, std::int64_t now);
  /// Publishes what the coalescing window holds (at its end, and before a stream ends).
  void flush_unsent(SourceChannel& ch);
  void publish_snapshots(SourceChannel& ch, std::span<const Snapshot> snapshots);
  void on_flush_timer(SourceChannel& ch);
  void update_source_fd(SourceChannel& ch);
  void housekeeping();
  void begin_drain(std::string_view why);
  void on_signal();
  void save_bias();
  void save_bias(SourceChannel& ch, std::size_t i);
  /// The source's online calibration as applied, with the file calibration under it.
  [[nodiscard]] std::optional<SavedMagCalibration> mag_calibration_to_save(
      const SourceChannel& ch) const;
  [[nodiscard]] bool several() const noexcept { return channels_.size() > 1; }
  [[nodiscard]] bool any_flowing() const;
  /// "source NAME: " before a log line about one source when there are several, else "".
  [[nodiscard]] std::string log_prefix(const SourceChannel& ch) const;
  /// Reads both clocks before a batch: the UTC stamp of its samples, a wall-clock step logged.
  void track_realtime(SourceChannel& ch);
  /// Debug lines for the state flags that changed with `snap`.
  void log_state_changes(SourceChannel& ch, const Snapshot& snap);
  [[nodiscard]] nlohmann::json sources_status() const;
  [[nodiscard]] const char* state_name(const SourceChannel& ch, bool quiet) const;
  /// Reads the edges of trigger line `i`.
  void on_trigger_line(std::size_t i);
  /// Publishes the TRIGGER records that the history can answer now.
  void resolve_triggers();
  [[nodiscard]] nlohmann::json triggers_status() const;

  DaemonParts parts_;
  Config& config_;
  std::shared_ptr<spdlog::logger> log_;
  EventLoop loop_;
  std::vector<std::unique_ptr<SourceChannel>> channels_;  // in config order; never empty
  /// The redundant output (config_.redundant): source number channels_.size() to clients.
  struct RedundantOutput {
    explicit RedundantOutput(RedundancySettings s) : logic(std::move(s)) {}
    Redundancy logic;
    std::vector<std::optional<std::size_t>> member_of_channel;  ///< per channel
    std::optional<Snapshot> current;
    History history;
    std::vector<Snapshot> batch;
    std::int64_t last_ns = 0;  ///< host time of its last record
  };
  std::optional<RedundantOutput> redundant_;
  [[nodiscard]] bool is_redundant(std::size_t source) const noexcept {
    return redundant_ && source == channels_.size();
  }
  /// Feeds the redundant output with `ch`'s new snapshots and publishes what it makes.
  void feed_redundant(const SourceChannel& ch, std::int64_t publish_ns);
  /// Logs the redundant output's events and sends them to its watchers.
  void publish_redundancy_events();
  std::unique_ptr<Publisher> publisher_;
  Fd housekeeping_timer_;
  Fd signal_fd_;
  Fd stop_event_;
  std::string own_socket_path_;  // removed at exit when this daemon created it

  std::int64_t started_ns_ = 0;
  bool source_started_ = false;
  bool draining_ = false;
  bool done_ = false;
  int exit_status_ = 0;  // 1 after a source failed for good or a lost gyro bias
  bool ready_sent_ = false;
  std::int64_t drain_deadline_ns_ = 0;
  std::int64_t last_watchdog_ns_ = 0;
  std::int64_t last_status_ns_ = 0;
  std::uint64_t watch_commands_ = 0;
  std::vector<drivers::Sample> batch_;
  TriggerQueue triggers_;             // edges waiting for the first source's orientation
  std::vector<std::int64_t> edges_;   // read_edges() buffer
  std::vector<bool> trigger_failed_;  // lines dropped after a read error
  RealtimeOffset realtime_;
};

}  // namespace quatd::daemon
