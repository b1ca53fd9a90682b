// SPDX-License-Identifier: MIT
#include "quatd/daemon/notifier.hpp"

#include <sys/socket.h>
#include <systemd/sd-daemon.h>

#include <string>

namespace quatd::daemon {

void SystemdNotifier::notify(std::string_view state) {
  const std::string s(state);
  sd_notify(0, s.c_str());
}

std::optional<std::int64_t> SystemdNotifier::watchdog_period_ns() const {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) <= 0 || usec == 0) return std::nullopt;
  return static_cast<std::int64_t>(usec) * 1000;
}

ActivatedSockets activated_sockets() {
  ActivatedSockets s;
  const int n = sd_listen_fds(1);
  for (int i = 0; i < n; ++i) {
    const int fd = SD_LISTEN_FDS_START + i;
    if (sd_is_socket_unix(fd, SOCK_STREAM, 1, nullptr, 0) > 0) {
      s.unix_fds.push_back(fd);
    } else if (sd_is_socket_inet(fd, 0, SOCK_STREAM, 1, 0) > 0) {
      s.tcp_fds.push_back(fd);
    } else {
      s.other.push_back(fd);
    }
  }
  return s;
}

}  // namespace quatd::daemon
