// SPDX-License-Identifier: MIT
// The daemon's own listening sockets (when systemd did not hand any over).
#pragma once

#include <sys/types.h>

#include <functional>
#include <stdexcept>
#include <string>

#include "quatd/daemon/event_loop.hpp"

namespace quatd::daemon {

/// A failure at run time that stops the daemon (exit status 1), e.g. the socket is in use.
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Creates the parent directory if missing (mode 0755), refuses when another process is
/// accepting on `path` (RuntimeError "another quatd is listening on …"), removes a stale
/// socket file, binds with `mode` (through the umask, never a chmod by path), sets `group`
/// (when not empty) without following a symlink, and listens. RuntimeError when the path no
/// longer names the socket it bound. `after_bind` runs right after bind() (tests swap the file
/// there).
Fd listen_unix(const std::string& path, mode_t mode, const std::string& group,
               const std::function<void()>& after_bind = {});
/// Binds and listens on IPv4 "HOST:PORT" (SO_REUSEADDR); RuntimeError when that fails.
Fd listen_tcp(const std::string& host_port);

}  // namespace quatd::daemon
