// SPDX-License-Identifier: MIT
// A socket file left by a crashed daemon would make bind() fail, but removing it blindly
// would steal the socket of a daemon that is still running: connect() first tells the two
// apart.
#include "quatd/daemon/listeners.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <grp.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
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

Fd listen_unix(const std::string& path, mode_t mode, const std::string& group,
               const std::function<void()>& after_bind) {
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
  // Resolve the group before anything exists on disk.
  std::optional<gid_t> gid;
  if (!group.empty()) {
    const struct group* g = ::getgrnam(group.c_str());
    // A configuration mistake, not a run-time failure: exit 2, like every other bad key.
    if (!g) throw ConfigError(fmt::format("socket.group: no group named '{}'", group));
    gid = g->gr_gid;
  }
  // On Linux fchmod() of a socket descriptor changes the socket's own inode, not the file that
  // bind() makes, and a chmod() by path after bind() follows a symlink put in its place. So
  // the umask gives the file its final mode as bind() creates it (0777 & ~umask).
  const mode_t old = ::umask(~mode & 0777);
  const int rc = ::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr));
  ::umask(old);
  if (rc != 0) throw RuntimeError(fmt::format("binding {}: {}", path, errno_text()));
  struct stat bound {};
  if (::lstat(path.c_str(), &bound) != 0 || !S_ISSOCK(bound.st_mode))
    throw RuntimeError(fmt::format("{}: replaced by something else right after bind", path));
  if (after_bind) after_bind();
  if (gid) {
    // Never follows a symlink: at worst the link itself changes group, and the check below
    // refuses to go on.
    if (::fchownat(AT_FDCWD, path.c_str(), static_cast<uid_t>(-1), *gid, AT_SYMLINK_NOFOLLOW) != 0)
      throw RuntimeError(fmt::format("chown {} to group {}: {}", path, group, errno_text()));
  }
  struct stat now {};
  if (::lstat(path.c_str(), &now) != 0 || now.st_dev != bound.st_dev || now.st_ino != bound.st_ino)
    throw RuntimeError(fmt::format("{}: replaced by something else while setting it up", path));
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
