// SPDX-License-Identifier: MIT
// Reading the daemon's JSON lines in tests, in-process or against the real executable.
#pragma once

#include <nlohmann/json.hpp>

#include "quatd/client/connection.hpp"

namespace quatd::testing {

/// How long a test waits for one line before it takes the stream as silent; a bound on a failing
/// test's wait, never a timing the test checks.
inline constexpr int kReadJsonTimeoutMs = 10000;

/// The next JSON line, or {"class":"NOTHING"} on a timeout or a closed connection.
inline nlohmann::json read_json(client::Connection& c, int timeout_ms = kReadJsonTimeoutMs) {
  const client::Message m = c.read_line(timeout_ms);
  if (m.kind != client::Message::Kind::kLine) return nlohmann::json{{"class", "NOTHING"}};
  return nlohmann::json::parse(m.data);
}

}  // namespace quatd::testing
