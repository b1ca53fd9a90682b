// SPDX-License-Identifier: MIT
// A socket file left by a crashed daemon would make bind() fail, but removing it blindly
// would steal the socket of a daemon that is still running: connect() first tells the two
// apart.
#include "quatd/daemon/listeners.hpp"

#include <arpa/inet.h>
#include <grp.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include <fmt/format.h>

#include "quatd/daemon/config.hpp"

namespace quatd::daemon {
namespace {

std::string errno_text() {
  return std::error_code(errno, std::generic_category()).message();
}

sockaddr_un unix_address(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.size() >= sizeof(a.sun_path))
    throw RuntimeError(fmt::format("socket path '{}' is too long", path));
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  return a;
}

}  // namespace

Fd listen_unix(const std::string& path, mode_t mode, const std::string& group) {
  const sockaddr_un addr = unix_address(path);
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec)
      throw RuntimeError(
          fmt::format("creating socket directory '{}': {}", parent.string(), ec.message()));
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode))
      throw RuntimeError(fmt::format("'{}' exists and is not a socket; not removing it", path));
    Fd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (::connect(probe.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0)
      throw RuntimeError(fmt::format("another quatd is listening on {}", path));
    ::unlink(path.c_str());
  }
  Fd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd.valid()) throw RuntimeError(fmt::format("socket: {}", errno_text()));
  // The mode is applied to the file after bind; a umask keeps it closed in between.
  const mode_t old = ::umask(0177);
  const int rc = ::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr));
  ::umask(old);
  if (rc != 0) throw RuntimeError(fmt::format("binding {}: {}", path, errno_text()));
  if (!group.empty()) {
    const struct group* g = ::getgrnam(group.c_str());
    if (!g) throw RuntimeError(fmt::format("socket.group: no group named '{}'", group));
    if (::chown(path.c_str(), static_cast<uid_t>(-1), g->gr_gid) != 0)
      throw RuntimeError(fmt::format("chown {} to group {}: {}", path, group, errno_text()));
  }
  if (::chmod(path.c_str(), mode) != 0)
    throw RuntimeError(fmt::format("chmod {}: {}", path, errno_text()));
  if (::listen(fd.get(), 64) != 0)
    throw RuntimeError(fmt::format("listen on {}: {}", path, errno_text()));
  return fd;
}

Fd listen_tcp(const std::string& host_port) {
  const HostPort hp = parse_host_port(host_port, "socket.listen");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(hp.port);
  ::inet_pton(AF_INET, hp.host.c_str(), &addr.sin_addr);
  Fd fd(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd.valid()) throw RuntimeError(fmt::format("socket: {}", errno_text()));
  const int one = 1;
  ::setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0)
    throw RuntimeError(fmt::format("binding TCP {}: {}", host_port, errno_text()));
  if (::listen(fd.get(), 64) != 0)
    throw RuntimeError(fmt::format("listen on TCP {}: {}", host_port, errno_text()));
  return fd;
}

}  // namespace quatd::daemon
