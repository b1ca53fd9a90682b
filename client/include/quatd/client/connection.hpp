// SPDX-License-Identifier: MIT
// Connection: one client connection to quatd (socket protocol v1, docs/protocol.md). Blocking
// connect, then reads with a timeout on every call so that no caller can hang on a silent
// daemon.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "quatd/client/record.hpp"
#include "quatd/client/shm_ring.hpp"

namespace quatd::client {

/// The settings of a `watch` command (docs/protocol.md "watch").
struct WatchOptions {
  FrameFormat format = FrameFormat::kQuaternion;
  bool binary = false;       ///< binary frames instead of JSON lines
  double rate_hz = 0;        ///< at most this many records per second of sample time; 0: every one
  std::string frame;         ///< "ENU", "NED" or "NWU"; empty: the daemon's output.frame
  std::string body;          ///< "FLU" or "FRD"; empty: the daemon's output.body
  std::uint32_t extras = 0;  ///< Extra bits (extras.hpp) every record should carry
  std::string source;        ///< the daemon's source (IMU) by name; empty: its first
  /// Records through a shared-memory ring (`"transport":"shm"`, binary frames, Unix socket
  /// only) instead of the socket: use watch_shm().
  bool shm = false;
};

/// A `"transport":"shm"` watch: the daemon's WATCH answer and the ring it passed.
struct ShmWatch {
  std::string answer;
  ShmReader reader;
};

/// One unit the server sent: a JSON line (without its '\n') or a whole binary frame.
struct Message {
  enum class Kind {
    kLine,     ///< `data` is one JSON object
    kFrame,    ///< `data` holds the bytes of one binary frame
    kClosed,   ///< the server closed the connection
    kTimeout,  ///< nothing complete arrived in time
  };
  Kind kind = Kind::kTimeout;
  std::string data;
};

/// The server ended the stream in order: it sent {"class":"END","reason":...} (its source
/// ended, e.g. a replay, or it was asked to stop) and closes the connection after it.
class StreamEnded : public std::runtime_error {
 public:
  explicit StreamEnded(std::string reason);
  [[nodiscard]] const std::string& reason() const noexcept { return reason_; }

 private:
  std::string reason_;
};

/// The connection closed without an END record: the daemon died, was killed, or dropped this
/// client (e.g. too many clients).
class ConnectionLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Connection {
 public:
  /// Connects to a Unix stream socket; throws std::system_error naming the path.
  static Connection connect_unix(const std::string& path);
  /// Connects to an IPv4 "HOST:PORT"; throws std::system_error or std::invalid_argument.
  static Connection connect_tcp(const std::string& host_port);

  Connection(Connection&& other) noexcept;
  Connection& operator=(Connection&& other) noexcept;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection();

  /// Reads the server's first line and checks it is a VERSION record of protocol 1; returns
  /// it. Throws std::runtime_error for anything else (timeout, closed, wrong protocol).
  std::string expect_greeting(int timeout_ms);
  /// Sends `command` and returns the first JSON line whose "class" is `answer_class` (and,
  /// with a `mark`, whose boolean field of that name is true, as `"poll":true`) or "ERROR"
  /// (streamed records before it are skipped). Throws std::runtime_error on timeout or when
  /// the server closes the connection.
  std::string request(std::string_view command, std::string_view answer_class, int timeout_ms,
                      std::string_view mark = {});
  /// `{"cmd":"get","at":T}`: the ORIENTATION line of the orientation at instant `t_s` (s, on
  /// the records' `t` clock, or UTC seconds since 1970 when `utc`), in the format and frames
  /// of this connection's last watch. Throws std::runtime_error with the daemon's message for
  /// an instant outside its history (docs/protocol.md "get").
  std::string get_at(double t_s, bool utc, int timeout_ms);

  /// Sends a watch command and waits for its WATCH answer (returned as sent). Throws
  /// std::runtime_error with the daemon's message when it refuses the settings.
  std::string watch(const WatchOptions& options, int timeout_ms);
  /// watch() through a shared-memory ring (options.shm is implied): the records are read from
  /// the returned reader, without system calls; this connection stays open for the
  /// subscription (closing it ends it) and brings the END line and answers to commands.
  /// Throws std::runtime_error with the daemon's message when it refuses (e.g. over TCP) or
  /// when no usable ring came with the answer.
  ShmWatch watch_shm(WatchOptions options, int timeout_ms);
  /// The oldest descriptor the daemon passed (SCM_RIGHTS) and nobody has taken yet, now the
  /// caller's to close; -1 when there is none.
  int take_fd() noexcept;
  /// The next ORIENTATION or SAMPLE record in either encoding, skipping other lines; nullopt
  /// when none arrived within `timeout_ms` (0: none has arrived yet; no wait; kBuffered: none
  /// is in the buffer, the socket is not read). Throws
  /// StreamEnded at the server's END record, ConnectionLost when the connection closed without
  /// one, std::runtime_error for an ERROR record.
  std::optional<Record> next_record(int timeout_ms);
  /// Like next_record(), and also hands back the JSON line the record came in (empty for a
  /// binary frame), for callers that pass records on as they were received.
  std::optional<Record> next_record(int timeout_ms, std::string& line);
  /// Called by next_record() with each line of the stream it skips that is neither a record
  /// nor END (a REDUNDANCY or TRIGGER line), before it reads on; none by default.
  void on_other_lines(std::function<void(std::string_view line)> handler) {
    other_lines_ = std::move(handler);
  }

  /// Sends `line` plus '\n' (blocking); throws std::system_error when the peer has gone.
  void send_line(std::string_view line);
  /// Sends raw bytes as they are (tests send malformed input with it).
  void send_raw(std::string_view bytes);
  /// The next line or frame, waiting at most `timeout_ms` in total; 0 takes only what has
  /// already arrived (the socket is read without waiting); kBuffered only what
  /// receive_available() or an earlier read put in the buffer (no system call).
  Message read(int timeout_ms);
  /// The next line or frame without waiting: from what is buffered, else from one
  /// non-blocking read of the socket (for callers that poll fd() themselves); kTimeout when
  /// nothing complete has arrived.
  Message read_ready();
  /// Reads, with one system call and without waiting, everything that has arrived (up to
  /// 64 KiB) into the buffer that read(kBuffered) and next_record(kBuffered) take from; true
  /// when anything (or the end of the connection) was there. A caller that polls the socket
  /// itself drains a wake-up with this and kBuffered reads: one recv for all its records.
  bool receive_available();
  /// The next JSON line, skipping binary frames; kTimeout / kClosed as for read().
  Message read_line(int timeout_ms);

  /// Timeout for read() and next_record(): only what is already buffered, no system call.
  static constexpr int kBuffered = -1;

  [[nodiscard]] int fd() const noexcept { return fd_; }
  /// Total bytes received so far.
  [[nodiscard]] std::uint64_t bytes_received() const noexcept { return received_; }

 private:
  explicit Connection(int fd) : fd_(fd) {}
  bool extract(Message& out);
  /// One recv() without waiting into the buffer; false when nothing was there.
  bool receive_once();

  void close_fds() noexcept;

  int fd_ = -1;
  std::deque<int> fds_;  ///< descriptors received, oldest first
  std::string buf_;
  std::size_t pos_ = 0;
  std::uint64_t received_ = 0;
  bool closed_ = false;
  std::function<void(std::string_view)> other_lines_;
};

}  // namespace quatd::client
