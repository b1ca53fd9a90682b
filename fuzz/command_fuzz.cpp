// SPDX-License-Identifier: MIT
// Fuzzes the daemon's client command parser (protocol v1 lines): any line gives a command or
// an error text, never a crash; accepted settings are in range, and every error reply built
// from the message is one JSON line.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <variant>

#include <nlohmann/json.hpp>

#include "fuzz_check.hpp"
#include "quatd/daemon/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quatd;
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  const auto cmd = daemon::parse_command(line);
  if (!cmd) {
    fuzz::require(!cmd.error().empty(), "an error without a message");
    const std::string reply = daemon::error_line(cmd.error());
    fuzz::require(!reply.empty() && reply.back() == '\n', "error reply is not one line");
    fuzz::require(reply.find('\n') == reply.size() - 1, "error reply spans several lines");
    const auto j = nlohmann::json::parse(reply, nullptr, false);
    fuzz::require(!j.is_discarded(), "error reply is not JSON");
    return 0;
  }
  (void)daemon::command_name(*cmd);
  (void)daemon::is_control(*cmd);
  if (const auto* w = std::get_if<daemon::WatchCommand>(&*cmd); w && w->rate_hz)
    fuzz::require(std::isfinite(*w->rate_hz) &&
                      (*w->rate_hz == 0.0 || (*w->rate_hz >= daemon::kMinWatchRateHz &&
                                              *w->rate_hz <= daemon::kMaxWatchRateHz)),
                  "watch rate out of range");
  if (const auto* h = std::get_if<daemon::SetHeadingCommand>(&*cmd))
    fuzz::require(std::isfinite(h->deg), "heading is not finite");
  return 0;
}
