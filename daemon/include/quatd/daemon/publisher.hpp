// SPDX-License-Identifier: MIT
// Publisher: the listening sockets and every connected client of socket protocol v1. All
// sockets are non-blocking; each client has its own bounded OutputQueue, written when the
// socket accepts data (EPOLLOUT only while the queue is non-empty), so a slow client costs the
// fusion loop one queue push per record and never a wait. What one peer may take is bounded:
// connection caps (all, TCP, per peer, slots kept for local clients), a command rate per
// client, and a time limit on connections that never complete a command line. A local client may
// instead watch through a shared-memory ring (docs/protocol.md "Shared memory"): one ring per
// combination of source and stream settings, shared by every client that asks for it and
// written once per record however many read it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <spdlog/logger.h>
#include <nlohmann/json_fwd.hpp>

#include "quatd/client/shm_ring.hpp"
#include "quatd/daemon/control_policy.hpp"
#include "quatd/daemon/decimator.hpp"
#include "quatd/daemon/event_loop.hpp"
#include "quatd/daemon/history.hpp"
#include "quatd/daemon/log_limiter.hpp"
#include "quatd/daemon/output_queue.hpp"
#include "quatd/daemon/protocol.hpp"

namespace quatd::daemon {

/// What the publisher needs from the rest of the daemon to answer commands.
class PublisherHost {
 public:
  virtual ~PublisherHost() = default;
  /// The STATUS record's daemon-wide fields (the publisher adds the per-client ones).
  [[nodiscard]] virtual nlohmann::json status() const = 0;
  /// Source `source`'s latest snapshot, for `poll`; nullopt before its first sample. Sources
  /// are numbered in configuration order; 0 is the default.
  [[nodiscard]] virtual const std::optional<Snapshot>& current(std::size_t source) const = 0;
  /// Source `source`'s recent snapshots, for `get`.
  [[nodiscard]] virtual const History& history(std::size_t source) const = 0;
  /// True when source `source` has sent no sample for longer than output.stale_after_s.
  [[nodiscard]] virtual bool stale(std::size_t source) const = 0;
  /// The number of the source called `name`, or the error reply's text (naming it and the
  /// known ones).
  [[nodiscard]] virtual tl::expected<std::size_t, std::string> find_source(
      std::string_view name) const = 0;
  /// Carries out an allowed control command on source `source`'s pipeline; returns an error
  /// message when it cannot.
  virtual std::optional<std::string> control(const Command& command, std::size_t source) = 0;
  /// A client sent an enabled watch command (for --wait-clients).
  virtual void on_watch() = 0;
  /// The host's monotonic clock, ns: command rates, line timeouts, accept back-off.
  [[nodiscard]] virtual std::int64_t now_ns() const = 0;
};

struct PublisherSettings {
  QueueLimits queue;                            ///< per-client queue limits
  EarthFrame default_frame = EarthFrame::kEnu;  ///< frame of a watch without "frame"
  BodyFrame default_body = BodyFrame::kFlu;     ///< body convention of a watch without "body"
  std::size_t max_clients = 64;                 ///< further connections get an ERROR and close
  std::size_t max_tcp_clients = 16;             ///< of which TCP at most
  std::size_t reserved_local_clients = 4;       ///< of max_clients, never given to TCP
  std::size_t max_clients_per_peer = 0;         ///< per TCP address / Unix uid; 0: no limit
  /// A connection with no command line this long after connecting, or with an unfinished line
  /// pending this long, is closed; 0: never.
  std::int64_t line_timeout_ns = 10'000'000'000;
  ControlPolicy control;
  std::string release = "0.0.0";  ///< VERSION greeting
  /// Per source (by number), the "source" field of its JSON records and WATCH answers; empty
  /// (or "" each) with one source, whose records stay as they always were.
  std::vector<std::string> source_labels;
};

class Publisher {
 public:
  /// Command lines handled per client per loop turn: a client flooding commands waits its
  /// turn behind the source and the other clients instead of holding the loop.
  static constexpr std::size_t kLinesPerTurn = 16;
  /// Command lines handled per loop turn for all clients together: however many clients
  /// flood at once, a turn's commands delay the next sample by a bounded amount.
  static constexpr std::size_t kLinesPerTurnAll = 64;
  /// Each client's command rate (a token bucket of kCommandBurst commands refilled at this
  /// rate): lines beyond it wait in the socket, unread, until tick() finds tokens again.
  static constexpr double kCommandsPerSecond = 100.0;
  static constexpr double kCommandBurst = 100.0;
  /// accept() failing for want of descriptors (EMFILE, ENFILE, ENOBUFS, ENOMEM) stops the
  /// listener for at least this long instead of retrying on every turn.
  static constexpr std::int64_t kAcceptPauseNs = 100'000'000;
  /// Each shared-memory ring's slots take about this many bytes (the largest power of two of
  /// slots that fits): 8192 quaternion frames, one second at 8 kHz; 4096 matrix or raw ones.
  static constexpr std::size_t kRingBytes = 512 * 1024;

  Publisher(EventLoop& loop, PublisherHost& host, PublisherSettings settings,
            std::shared_ptr<spdlog::logger> log);
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  /// Takes a listening socket (made non-blocking here) and accepts on it.
  void add_listener(Fd listener, Transport transport);

  /// Periodic work (the daemon calls it at 10 Hz): listeners paused at the fd limit resume,
  /// clients out of command tokens are read again, and connections past the line timeout close.
  void tick();

  /// Queues the batch's snapshots (in order) for every watching client whose decimator lets
  /// them through, and writes each such client's queue as far as its socket takes it.
  void publish(std::span<const Snapshot> batch);
  /// As above, with the host time of publication (the records' "latency" is taken from it),
  /// for the clients watching source `source` only.
  void publish(std::span<const Snapshot> batch, std::int64_t publish_ns, std::size_t source = 0);

  /// A ready-made JSON line about source `source` (a REDUNDANCY event) for every client
  /// watching it; like a record, among the oldest a slow client loses.
  void publish_line(std::size_t source, const std::string& line);
  /// A TRIGGER record (protocol.hpp trigger_record) for every client watching with
  /// "triggers":true.
  void publish_trigger(std::string_view name, std::uint64_t seq, std::int64_t t_ns,
                       const tl::expected<Snapshot, std::string>& at);

  /// SIGHUP: new limits, default frame and control policy; clients keep their streams.
  void set_settings(const PublisherSettings& settings);

  [[nodiscard]] std::size_t clients() const noexcept { return clients_.size(); }
  /// Shared-memory rings in use (each has at least one watching client).
  [[nodiscard]] std::size_t rings() const noexcept { return rings_.size(); }
  [[nodiscard]] std::size_t watching() const noexcept;
  /// True when every client's queue is empty (used to drain before exit).
  [[nodiscard]] bool flushed() const noexcept;
  /// Records dropped for clients, summed over all connections since start.
  [[nodiscard]] std::uint64_t dropped_total() const noexcept;
  /// Closes every client connection and stops listening.
  void close_all() noexcept;
  /// Stops accepting new connections (draining at exit).
  void stop_listening() noexcept;
  /// Queues {"class":"END","reason":...} after the stream of every watching client, so that
  /// a client can tell the daemon's orderly end (a replay that ended, a stop request) from a
  /// connection lost when the daemon dies.
  void end_streams(std::string_view reason);
  /// The same for the clients watching source `source` only (it ended or failed for good
  /// beside others): they stop watching and stay connected, free to watch another source.
  void end_streams_of(std::size_t source, std::string_view reason);

 private:
  /// A shared-memory ring and the stream it carries; lives while a client watches through it.
  struct Ring {
    std::size_t source = 0;
    StreamSettings settings;
    Decimator decimator;
    client::ShmRingWriter writer;
    std::size_t readers = 0;  ///< clients watching through it
  };
  struct Client {
    std::uint64_t id = 0;
    Fd fd;
    Transport transport = Transport::kUnix;
    std::optional<PeerCredentials> peer;
    std::string inbuf;
    OutputQueue queue;
    bool watching = false;
    std::size_t source = 0;  ///< the source its watch chose; poll, get and controls use it too
    StreamSettings settings;
    Decimator decimator;
    Ring* ring = nullptr;  ///< watching through this shared-memory ring instead of the socket
    bool read_closed = false;
    bool out_armed = false;
    bool dead = false;        ///< a write found the peer gone
    bool backlogged = false;  ///< lines left over after its budget; resume() is deferred
    bool throttled = false;   ///< out of command tokens: not read until tick() refills them
    double tokens = kCommandBurst;
    std::int64_t tokens_ns = 0;  ///< when `tokens` was last refilled
    std::int64_t connected_ns = 0;
    bool sent_command = false;                     ///< a non-blank line has come
    std::optional<std::int64_t> partial_since_ns;  ///< an unfinished line waits since then
    std::string peer_key;  ///< for max_clients_per_peer: "tcp:ADDRESS" or "uid:N"; "" none
    LogLimiter refusal_log;
  };
  struct Listener {
    Fd fd;
    Transport transport;
    std::optional<std::int64_t> paused_until_ns;  ///< out of the loop until then (fd limit)
  };

  /// END to the watching clients `which` picks; with `stop_watching` they stop watching.
  void end_streams_where(std::string_view reason, const std::function<bool(const Client&)>& which,
                         bool stop_watching);
  void accept_on(Listener& l);
  /// Why a new connection of `transport` from `peer_key` is refused; nullopt: accepted.
  [[nodiscard]] std::optional<std::string> admission(Transport transport,
                                                     const std::string& peer_key) const;
  /// Adds the tokens earned since the last refill (at most kCommandBurst).
  void refill(Client& c, std::int64_t now_ns) const noexcept;
  /// Records whether c.inbuf holds an unfinished line only (for the line timeout).
  void note_partial(Client& c) const;
  [[nodiscard]] bool timed_out(const Client& c, std::int64_t now_ns) const noexcept;
  void on_client_event(std::uint64_t id, std::uint32_t events);
  /// Reads and handles at most kLinesPerTurn lines; false when the client must be closed.
  bool read_from(Client& c);
  /// Handles whole lines of c.inbuf while `budget` lasts (decremented); false: close it.
  bool handle_lines(Client& c, std::size_t& budget);
  /// A client that has said all it will say, wants no stream and has its answers: it goes.
  static bool finished(const Client& c) noexcept;
  /// The deferred continuation of a backlogged client's read_from().
  void resume(std::uint64_t id);
  void handle_line(Client& c, std::string_view line);
  /// The watch command's work for an enabled watch through the socket or a ring.
  void start_watch(Client& c, const WatchCommand& w, std::size_t source);
  /// `attached`, when valid, is passed to the peer with the record's first byte.
  void send(Client& c, std::string record, bool droppable, Fd attached = Fd());
  /// The ring for `source` and `s` (made when none exists yet; throws std::system_error when
  /// the memfd cannot be made); its readers are the caller's to count.
  Ring& ring_for(std::size_t source, const StreamSettings& s);
  /// The client stops watching through its ring, which ends when it was the last reader.
  void leave_ring(Client& c) noexcept;
  /// Ends ring `r` and lets it go (its last reader left).
  void leave_ring_of(Ring& r) noexcept;
  /// Writes the batch into the rings of source `source` and wakes their readers.
  void publish_rings(std::span<const Snapshot> batch, std::int64_t publish_ns, std::size_t source);
  /// Sample `sample` of the current batch encoded as `s` asks, encoded once per batch.
  SharedRecord encoded_for(std::size_t sample, const Snapshot& snap, const StreamSettings& s,
                           std::int64_t publish_ns, std::string_view label);
  /// Writes what the socket takes and arms/disarms EPOLLOUT; false when the peer is gone.
  bool flush(Client& c);
  /// Arms EPOLLOUT when bytes are left in the queue after a write.
  void arm_if_left(Client& c);
  void close_client(std::uint64_t id, std::string_view why);
  std::uint32_t events_for(const Client& c) const noexcept;

  EventLoop& loop_;
  PublisherHost& host_;
  PublisherSettings settings_;
  std::shared_ptr<spdlog::logger> log_;
  std::vector<std::unique_ptr<Listener>> listeners_;
  std::map<std::uint64_t, std::unique_ptr<Client>> clients_;
  std::vector<std::unique_ptr<Ring>> rings_;
  std::uint64_t next_id_ = 1;
  std::uint64_t dropped_closed_ = 0;   // dropped counts of clients already gone
  std::vector<SharedRecord> encoded_;  // publish()'s encodings, kept for its capacity
  struct EncodedExtras {
    std::size_t sample;
    StreamSettings settings;
    SharedRecord record;
  };
  std::vector<EncodedExtras> encoded_extras_;  // the same for clients that asked for extras
  SharedRecord encoded_with_extras(std::size_t sample, const Snapshot& snap,
                                   const StreamSettings& s, std::int64_t publish_ns,
                                   std::string_view label);
  /// The "source" field of source `source`'s records ("" none).
  [[nodiscard]] std::string_view label(std::size_t source) const noexcept;
  /// The client's encoding options for source `c.source`.
  [[nodiscard]] EncodeOptions options_for(const Client& c, std::uint16_t extra_flags,
                                          std::int64_t publish_ns) const;
  // Repeated warnings that peers or the system can cause, one line per interval each.
  LogLimiter accept_log_, refused_log_, overlong_log_, unread_log_, timeout_log_, ring_log_;
  std::uint64_t lines_turn_ = 0;  // the loop turn that lines_this_turn_ counts
  std::size_t lines_this_turn_ = 0;
};

}  // namespace quatd::daemon
