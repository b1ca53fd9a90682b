// SPDX-License-Identifier: MIT
// A unit on the wire starts with '{' (a JSON line) or with the frame magic 'Q' (a binary frame
// whose size follows from its format byte), so the two can be told apart without any state.
#include "quatd/client/connection.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "quatd/client/binary_frame.hpp"

namespace quatd::client {
namespace {

std::system_error sys_error(const std::string& what) {
  return {errno, std::generic_category(), what};
}

std::int64_t now_ms() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1'000'000;
}

// Descriptors waiting to be taken; beyond this many the oldest are closed, so that a peer
// passing descriptors nobody asked for cannot exhaust this process's.
constexpr std::size_t kMaxKeptFds = 8;

// Keeps the SCM_RIGHTS descriptors of a received message in `fds`.
void keep_fds(msghdr& msg, std::deque<int>& fds) noexcept {
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_RIGHTS) continue;
    const std::size_t count = (c->cmsg_len - CMSG_LEN(0)) / sizeof(int);
    for (std::size_t i = 0; i < count; ++i) {
      int f = -1;
      std::memcpy(&f, CMSG_DATA(c) + i * sizeof(int), sizeof(int));
      fds.push_back(f);
    }
  }
  while (fds.size() > kMaxKeptFds) {
    ::close(fds.front());
    fds.pop_front();
  }
}

}  // namespace

Connection Connection::connect_unix(const std::string& path) {
  sockaddr_un addr{};
  if (path.size() >= sizeof(addr.sun_path))
    throw std::invalid_argument(fmt::format("socket path too long: {}", path));
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw sys_error("socket");
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    const auto e = sys_error(fmt::format("connecting to {}", path));
    ::close(fd);
    throw e;
  }
  return Connection(fd);
}

Connection Connection::connect_tcp(const std::string& host_port) {
  const auto colon = host_port.rfind(':');
  if (colon == std::string::npos)
    throw std::invalid_argument(fmt::format("'{}': expected HOST:PORT", host_port));
  const std::string host = host_port.substr(0, colon);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  int port = 0;
  try {
    port = std::stoi(host_port.substr(colon + 1));
  } catch (const std::exception&) {
    port = -1;
  }
  if (port <= 0 || port > 65535 || ::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1)
    throw std::invalid_argument(fmt::format("'{}': expected IPv4 HOST:PORT", host_port));
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw sys_error("socket");
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    const auto e = sys_error(fmt::format("connecting to {}", host_port));
    ::close(fd);
    throw e;
  }
  return Connection(fd);
}

Connection::Connection(Connection&& o) noexcept
    : fd_(o.fd_),
      fds_(std::move(o.fds_)),
      buf_(std::move(o.buf_)),
      pos_(o.pos_),
      received_(o.received_),
      closed_(o.closed_) {
  o.fd_ = -1;
}

Connection& Connection::operator=(Connection&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    close_fds();
    fd_ = o.fd_;
    o.fd_ = -1;
    fds_ = std::move(o.fds_);
    o.fds_.clear();
    buf_ = std::move(o.buf_);
    pos_ = o.pos_;
    received_ = o.received_;
    closed_ = o.closed_;
  }
  return *this;
}

Connection::~Connection() {
  if (fd_ >= 0) ::close(fd_);
  close_fds();
}

void Connection::close_fds() noexcept {
  for (const int f : fds_)
    ::close(f);
  fds_.clear();
}

int Connection::take_fd() noexcept {
  if (fds_.empty()) return -1;
  const int f = fds_.front();
  fds_.pop_front();
  return f;
}

void Connection::send_raw(std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw sys_error("sending to quatd");
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

void Connection::send_line(std::string_view line) {
  std::string s(line);
  s += '\n';
  send_raw(s);
}

bool Connection::extract(Message& out) {
  if (pos_ > 65536) {
    buf_.erase(0, pos_);
    pos_ = 0;
  }
  const std::size_t avail = buf_.size() - pos_;
  if (avail == 0) return false;
  if (buf_[pos_] == static_cast<char>(kFrameMagic[0])) {
    if (avail < kFrameHeaderSize) return false;
    const std::size_t size =
        frame_size({reinterpret_cast<const std::uint8_t*>(buf_.data() + pos_), avail});
    if (size == 0) {
      // Not a frame we know: hand the rest over as a line so the caller sees the garbage.
      out = {Message::Kind::kLine, buf_.substr(pos_)};
      pos_ = buf_.size();
      return true;
    }
    if (avail < size) return false;
    out = {Message::Kind::kFrame, buf_.substr(pos_, size)};
    pos_ += size;
    return true;
  }
  const auto nl = buf_.find('\n', pos_);
  if (nl == std::string::npos) return false;
  out = {Message::Kind::kLine, buf_.substr(pos_, nl - pos_)};
  pos_ = nl + 1;
  return true;
}

bool Connection::receive_once() {
  for (;;) {
    char chunk[65536];
    // recvmsg() rather than recv(): a descriptor the daemon passes (a watch's ring) would
    // otherwise be thrown away with its message.
    constexpr std::size_t kMaxFds = 4;
    alignas(cmsghdr) char control[CMSG_SPACE(kMaxFds * sizeof(int))];
    iovec iov{chunk, sizeof(chunk)};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT | MSG_CMSG_CLOEXEC);
    if (n > 0) keep_fds(msg, fds_);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return false;
      if (errno == ECONNRESET) {
        closed_ = true;
        return true;
      }
      throw sys_error("reading from quatd");
    }
    if (n == 0) {
      closed_ = true;
      return true;
    }
    received_ += static_cast<std::uint64_t>(n);
    buf_.append(chunk, static_cast<std::size_t>(n));
    return true;
  }
}

bool Connection::receive_available() {
  if (closed_) return false;
  return receive_once();
}

Message Connection::read(int timeout_ms) {
  Message m;
  if (timeout_ms == kBuffered) {
    if (extract(m)) return m;
    if (closed_) return {Message::Kind::kClosed, {}};
    return {Message::Kind::kTimeout, {}};
  }
  const std::int64_t deadline = now_ms() + timeout_ms;
  for (;;) {
    if (extract(m)) return m;
    if (closed_) return {Message::Kind::kClosed, {}};
    const std::int64_t left = deadline - now_ms();
    if (left <= 0) {
      // No time left: the socket is still looked at once (a recv that does not wait, no
      // poll), so that timeout 0 takes what has arrived.
      if (receive_once() && extract(m)) return m;
      if (closed_) return {Message::Kind::kClosed, {}};
      return {Message::Kind::kTimeout, {}};
    }
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left));
    if (r < 0) {
      if (errno == EINTR) continue;
      throw sys_error("waiting for quatd");
    }
    // Without waiting even after poll: a readiness that is gone by the recv cannot block.
    if (r > 0) receive_once();
  }
}

Message Connection::read_ready() {
  Message m;
  if (extract(m)) return m;
  if (!closed_) {
    receive_once();
    if (extract(m)) return m;
  }
  return {closed_ ? Message::Kind::kClosed : Message::Kind::kTimeout, {}};
}

Message Connection::read_line(int timeout_ms) {
  const std::int64_t deadline = now_ms() + timeout_ms;
  for (;;) {
    const auto left = static_cast<int>(std::max<std::int64_t>(0, deadline - now_ms()));
    Message m = read(left);
    if (m.kind != Message::Kind::kFrame) return m;
  }
}

}  // namespace quatd::client

namespace quatd::client {

StreamEnded::StreamEnded(std::string reason)
    : std::runtime_error("quatd ended the stream (" + reason + ")"), reason_(std::move(reason)) {}

std::string Connection::expect_greeting(int timeout_ms) {
  const Message m = read_line(timeout_ms);
  if (m.kind == Message::Kind::kTimeout) throw std::runtime_error("no greeting from quatd");
  if (m.kind == Message::Kind::kClosed)
    throw std::runtime_error("quatd closed the connection (too many clients?)");
  const auto j = nlohmann::json::parse(m.data, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("class", "") != "VERSION")
    throw std::runtime_error(fmt::format("not a quatd greeting: {}", m.data));
  if (j.value("proto", 0) != 1)
    throw std::runtime_error(fmt::format("unsupported protocol version in {}", m.data));
  return m.data;
}

std::string Connection::request(std::string_view command, std::string_view answer_class,
                                int timeout_ms, std::string_view mark) {
  send_line(command);
  const std::int64_t deadline = now_ms() + timeout_ms;
  for (;;) {
    const auto left = static_cast<int>(std::max<std::int64_t>(0, deadline - now_ms()));
    const Message m = read_line(left);
    if (m.kind == Message::Kind::kTimeout)
      throw std::runtime_error(fmt::format("no {} answer from quatd", answer_class));
    if (m.kind == Message::Kind::kClosed) throw std::runtime_error("quatd closed the connection");
    const auto j = nlohmann::json::parse(m.data, nullptr, false);
    if (j.is_discarded() || !j.is_object()) continue;
    const std::string cls = j.value("class", "");
    if (cls == answer_class && (mark.empty() || j.value(std::string(mark), false))) return m.data;
    if (cls == "ERROR") throw std::runtime_error("quatd: " + j.value("message", std::string()));
  }
}

std::string Connection::get_at(double t_s, bool utc, int timeout_ms) {
  nlohmann::json cmd = {{"cmd", "get"}, {"at", t_s}};
  if (utc) cmd["clock"] = "utc";
  return request(cmd.dump(), "ORIENTATION", timeout_ms, "get");
}

}  // namespace quatd::client

namespace quatd::client {

std::string Connection::watch(const WatchOptions& o, int timeout_ms) {
  nlohmann::json cmd = {{"cmd", "watch"},
                        {"format", std::string(format_name(o.format))},
                        {"encoding", o.binary || o.shm ? "binary" : "json"},
                        {"rate", o.rate_hz}};
  if (!o.frame.empty()) cmd["frame"] = o.frame;
  if (!o.body.empty()) cmd["body"] = o.body;
  if (!o.source.empty()) cmd["source"] = o.source;
  if (o.extras != 0) {
    nlohmann::json names = nlohmann::json::array();
    for (std::size_t i = 0; i < kExtras.size(); ++i)
      if ((o.extras >> i) & 1u) names.push_back(std::string(kExtras[i].name));
    cmd["extras"] = names;
  }
  if (o.shm) cmd["transport"] = "shm";
  return request(cmd.dump(), "WATCH", timeout_ms);
}

ShmWatch Connection::watch_shm(WatchOptions options, int timeout_ms) {
  options.shm = true;
  options.binary = true;
  close_fds();  // only the answer's descriptor is the ring
  std::string answer = watch(options, timeout_ms);
  const int ring = take_fd();
  if (ring < 0) throw std::runtime_error("quatd sent no ring with its WATCH answer");
  std::optional<std::uint64_t> start;
  const auto j = nlohmann::json::parse(answer, nullptr, false);
  if (j.is_object() && j.contains("ring") && j["ring"].is_object() &&
      j["ring"].value("start", nlohmann::json()).is_number_unsigned())
    start = j["ring"]["start"].get<std::uint64_t>();
  return {std::move(answer), ShmReader(ring, start)};
}

std::optional<Record> Connection::next_record(int timeout_ms) {
  std::string line;
  return next_record(timeout_ms, line);
}

std::optional<Record> Connection::next_record(int timeout_ms, std::string& line) {
  const bool buffered = timeout_ms == kBuffered;
  const std::int64_t deadline = buffered ? 0 : now_ms() + timeout_ms;
  for (;;) {
    const int left =
        buffered ? kBuffered : static_cast<int>(std::max<std::int64_t>(0, deadline - now_ms()));
    Message m = read(left);
    switch (m.kind) {
      case Message::Kind::kTimeout:
        return std::nullopt;
      case Message::Kind::kClosed:
        throw ConnectionLost("quatd closed the connection without ending the stream");
      case Message::Kind::kFrame: {
        const auto f =
            decode_frame({reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()});
        if (!f) throw std::runtime_error("malformed binary frame from quatd");
        line.clear();
        return to_record(*f);
      }
      case Message::Kind::kLine:
        if (auto r = parse_record(m.data)) {
          line = std::move(m.data);
          return r;
        }
        // Not a record (parsed again: such lines are rare). END is the last line of a stream.
        if (const auto j = nlohmann::json::parse(m.data, nullptr, false);
            j.is_object() && j.value("class", "") == "END")
          throw StreamEnded(j.value("reason", std::string()));
        if (other_lines_) other_lines_(m.data);
        break;
    }
  }
}

}  // namespace quatd::client
