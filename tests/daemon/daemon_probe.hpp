// SPDX-License-Identifier: MIT
// What fault tests look at in a running quatd: its status (once, or until a condition holds,
// bounded), its VmRSS, the records a watching client has received (all finite), and the
// environment that keeps AddressSanitizer's RSS comparable.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "quatd/client/connection.hpp"

namespace quatd::testing {

inline constexpr int kProbeTimeoutMs = 10000;

/// Under AddressSanitizer freed memory sits in a quarantine of up to 256 MiB, which would look
/// like growth; a small quarantine keeps an RSS comparison meaningful.
inline std::vector<std::pair<std::string, std::string>> child_env() {
  const char* asan = std::getenv("ASAN_OPTIONS");
  return {{"ASAN_OPTIONS", std::string(asan ? asan : "") + ":quarantine_size_mb=8"}};
}

inline nlohmann::json status(client::Connection& c) {
  return nlohmann::json::parse(c.request(R"({"cmd":"status"})", "STATUS", kProbeTimeoutMs));
}

/// Asks for status until `pred` holds (at most 300 tries, 20 ms apart); returns the last one.
template <class Pred>
nlohmann::json status_until(client::Connection& c, Pred pred) {
  nlohmann::json s;
  for (int tries = 0; tries < 300; ++tries) {
    s = status(c);
    if (pred(s)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return s;
}

/// VmRSS of `pid` in KiB, from /proc/PID/status; -1 when not found.
inline long rss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

inline bool all_finite_numbers(const nlohmann::json& a) {
  if (!a.is_array() || a.empty()) return false;
  for (const auto& v : a) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) return false;
  }
  return true;
}

/// Reads the records already sent (waiting `wait_ms` for each, at most `stop_at`); every
/// orientation must be finite. Returns how many ORIENTATION records came.
inline std::size_t read_records(client::Connection& c, int wait_ms,
                                std::size_t stop_at = SIZE_MAX) {
  std::size_t got = 0;
  while (got < stop_at) {
    const client::Message m = c.read_line(wait_ms);
    if (m.kind != client::Message::Kind::kLine) break;
    const nlohmann::json j = nlohmann::json::parse(m.data);
    if (j["class"] != "ORIENTATION") continue;
    EXPECT_TRUE(all_finite_numbers(j["q"])) << m.data;
    ++got;
  }
  return got;
}

}  // namespace quatd::testing
