// SPDX-License-Identifier: MIT
// Who may send control commands (reset, set_heading, tare): nobody unless the configuration
// enables them, and then only Unix-socket peers whose uid or primary gid (SO_PEERCRED) is
// allowed; never a TCP peer, whose identity the kernel cannot vouch for.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

namespace quatd::daemon {

struct PeerCredentials {
  pid_t pid = 0;
  uid_t uid = 0;
  gid_t gid = 0;
};

/// The peer of a connected Unix socket (SO_PEERCRED); nullopt when the kernel gives none.
std::optional<PeerCredentials> peer_credentials(int fd) noexcept;

enum class Transport { kUnix, kTcp };

struct ControlPolicy {
  bool enabled = false;     ///< [control] enabled, default false
  std::vector<uid_t> uids;  ///< [control] allow_uids, default none
  std::vector<gid_t> gids;  ///< [control] allow_gids, default none
  friend bool operator==(const ControlPolicy&, const ControlPolicy&) = default;
};

/// nullopt when the peer may send control commands, else the reason for the refusal.
std::optional<std::string> control_refusal(const ControlPolicy& policy, Transport transport,
                                           const std::optional<PeerCredentials>& peer);

}  // namespace quatd::daemon
