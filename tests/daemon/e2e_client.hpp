// SPDX-License-Identifier: MIT
// Helpers for tests that run the real quatd executable (QUATD_PATH) and talk to it as a client:
// its arguments, a bounded connect, JSON reads and a watch. Every wait is bounded.
#pragma once

#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "json_lines.hpp"
#include "quatd/client/connection.hpp"

namespace quatd::testing {

inline constexpr int kE2eTimeoutMs = 10000;

/// quatd's argv for `source` on the Unix socket `socket`, logging to stderr, plus `extra`.
inline std::vector<std::string> quatd_args(const std::string& socket, const std::string& source,
                                           std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {QUATD_PATH, "--source",     source,  "--socket",
                                socket,     "--log-target", "stderr"};
  if (::geteuid() == 0) a.push_back("--allow-root");  // CI containers often run as root
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

/// Connects as soon as the daemon accepts (bounded).
/// Connects to a Unix socket path, or with `tcp` to "HOST:PORT" (the daemon makes its TCP
/// listener after its Unix socket, so the socket file appearing does not mean the port is open).
inline client::Connection connect_when_ready(const std::string& path, bool tcp = false) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  for (;;) {
    try {
      return tcp ? client::Connection::connect_tcp(path) : client::Connection::connect_unix(path);
    } catch (const std::exception&) {
      if (std::chrono::steady_clock::now() > until) throw;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
}

/// The orderly end of a stream (docs/protocol.md): the END record with `reason` as the last
/// line, then the connection closes.
inline void expect_stream_end(client::Connection& c, const std::string& reason) {
  const client::Message end = c.read(kE2eTimeoutMs);
  ASSERT_EQ(end.kind, client::Message::Kind::kLine);
  EXPECT_EQ(nlohmann::json::parse(end.data),
            (nlohmann::json{{"class", "END"}, {"reason", reason}}));
  EXPECT_EQ(c.read(kE2eTimeoutMs).kind, client::Message::Kind::kClosed);
}

/// Reads a JSON stream to its END (docs/protocol.md), checks that the connection closes after
/// it and returns how many records came before it (-1 if the stream stopped without END).
inline long records_until_end(client::Connection& c) {
  long n = 0;
  for (;;) {
    const client::Message m = c.read_line(kE2eTimeoutMs);
    if (m.kind != client::Message::Kind::kLine) return -1;
    if (nlohmann::json::parse(m.data).value("class", "") == "END") break;
    ++n;
  }
  EXPECT_EQ(c.read(kE2eTimeoutMs).kind, client::Message::Kind::kClosed);
  return n;
}

/// Connects, checks the greeting, sends `command` and checks the WATCH answer.
inline client::Connection watch(const std::string& socket, const std::string& command) {
  client::Connection c = connect_when_ready(socket);
  EXPECT_EQ(read_json(c)["class"], "VERSION");
  c.send_line(command);
  EXPECT_EQ(read_json(c)["class"], "WATCH");
  return c;
}

}  // namespace quatd::testing
