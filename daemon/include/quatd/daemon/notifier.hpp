// SPDX-License-Identifier: MIT
// Notifier: the service manager's side channel (sd_notify: READY=1, STATUS=, WATCHDOG=1,
// STOPPING=1). An interface so the daemon can be tested without systemd.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace quatd::daemon {

class Notifier {
 public:
  virtual ~Notifier() = default;
  /// Sends one notification such as "READY=1" or "STATUS=…"; failures are ignored (there may
  /// be no service manager at all).
  virtual void notify(std::string_view state) = 0;
  /// The watchdog period the service manager asked for (WatchdogSec=), or nullopt.
  [[nodiscard]] virtual std::optional<std::int64_t> watchdog_period_ns() const = 0;
};

/// libsystemd's sd_notify; does nothing when NOTIFY_SOCKET is unset.
class SystemdNotifier final : public Notifier {
 public:
  void notify(std::string_view state) override;
  [[nodiscard]] std::optional<std::int64_t> watchdog_period_ns() const override;
};

/// Sockets handed over by systemd socket activation (sd_listen_fds), sorted by kind.
struct ActivatedSockets {
  std::vector<int> unix_fds;  ///< AF_UNIX stream listeners
  std::vector<int> tcp_fds;   ///< AF_INET / AF_INET6 stream listeners
  std::vector<int> other;     ///< anything else (refused, closed by the daemon)
};
/// Reads LISTEN_FDS/LISTEN_PID once (and unsets them).
ActivatedSockets activated_sockets();

}  // namespace quatd::daemon
