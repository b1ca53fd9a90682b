// SPDX-License-Identifier: MIT
// Connection: one client connection to quatd (socket protocol v1, docs/protocol.md). Blocking
// connect, then reads with a timeout on every call so that no caller can hang on a silent
// daemon.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace quatd::client {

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
  /// Sends `command` and returns the first JSON line whose "class" is `answer_class` or
  /// "ERROR" (streamed records before it are skipped). Throws std::runtime_error on timeout
  /// or when the server closes the connection.
  std::string request(std::string_view command, std::string_view answer_class, int timeout_ms);

  /// Sends `line` plus '\n' (blocking); throws std::system_error when the peer has gone.
  void send_line(std::string_view line);
  /// Sends raw bytes as they are (tests send malformed input with it).
  void send_raw(std::string_view bytes);
  /// The next line or frame, waiting at most `timeout_ms` in total.
  Message read(int timeout_ms);
  /// The next JSON line, skipping binary frames; kTimeout / kClosed as for read().
  Message read_line(int timeout_ms);

  [[nodiscard]] int fd() const noexcept { return fd_; }
  /// Total bytes received so far.
  [[nodiscard]] std::uint64_t bytes_received() const noexcept { return received_; }

 private:
  explicit Connection(int fd) : fd_(fd) {}
  bool extract(Message& out);

  int fd_ = -1;
  std::string buf_;
  std::size_t pos_ = 0;
  std::uint64_t received_ = 0;
  bool closed_ = false;
};

}  // namespace quatd::client
