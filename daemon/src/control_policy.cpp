// SPDX-License-Identifier: MIT
#include "quatd/daemon/control_policy.hpp"

#include <sys/socket.h>

#include <algorithm>

#include <fmt/format.h>

namespace quatd::daemon {

std::optional<PeerCredentials> peer_credentials(int fd) noexcept {
  ucred cred{};
  socklen_t len = sizeof(cred);
  if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0 || len != sizeof(cred))
    return std::nullopt;
  return PeerCredentials{cred.pid, cred.uid, cred.gid};
}

std::optional<std::string> control_refusal(const ControlPolicy& policy, Transport transport,
                                           const std::optional<PeerCredentials>& peer) {
  if (!policy.enabled) return "control commands are disabled ([control] enabled = false)";
  if (transport != Transport::kUnix) return "control commands are refused over TCP";
  if (!peer) return "control refused: peer credentials unavailable";
  const bool uid_ok =
      std::find(policy.uids.begin(), policy.uids.end(), peer->uid) != policy.uids.end();
  const bool gid_ok =
      std::find(policy.gids.begin(), policy.gids.end(), peer->gid) != policy.gids.end();
  if (uid_ok || gid_ok) return std::nullopt;
  return fmt::format("control refused: uid {} / gid {} not in [control] allow_uids/allow_gids",
                     peer->uid, peer->gid);
}

}  // namespace quatd::daemon
