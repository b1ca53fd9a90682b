// SPDX-License-Identifier: MIT
// Each sample is encoded at most once per (format, encoding, frame) however many clients ask
// for it, into one buffer that every such client's queue shares; each client is written right
// after its records of a batch are queued (one write per client per batch), so an idle client
// sees its record without waiting for another loop turn, and only a full socket leaves bytes
// queued (then EPOLLOUT is armed until the queue is empty).
#include "quatd/daemon/publisher.hpp"

#include <fcntl.h>
#include <sys/epoll.h>
#include <sys/socket.h>

#include <array>
#include <cerrno>
#include <vector>

#include <nlohmann/json.hpp>

#include "quatd/client/binary_frame.hpp"

namespace quatd::daemon {
namespace {

void set_nonblocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
}

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

}  // namespace

Publisher::Publisher(EventLoop& loop, PublisherHost& host, PublisherSettings settings,
                     std::shared_ptr<spdlog::logger> log)
    : loop_(loop), host_(host), settings_(std::move(settings)), log_(std::move(log)) {}

Publisher::~Publisher() {
  close_all();
}

void Publisher::add_listener(Fd listener, Transport transport) {
  set_nonblocking(listener.get());
  auto l = std::make_unique<Listener>(Listener{std::move(listener), transport});
  Listener* raw = l.get();
  loop_.add(raw->fd.get(), EPOLLIN, [this, raw](std::uint32_t) { accept_on(*raw); });
  listeners_.push_back(std::move(l));
}

void Publisher::stop_listening() noexcept {
  for (auto& l : listeners_)
    loop_.remove(l->fd.get());
  listeners_.clear();
}

void Publisher::end_streams(std::string_view reason) {
  const std::string line =
      nlohmann::json{{"class", "END"}, {"reason", std::string(reason)}}.dump() + "\n";
  std::vector<std::uint64_t> gone;
  for (auto& [id, c] : clients_) {
    if (!c->watching) continue;
    send(*c, line, false);
    if (c->dead) gone.push_back(id);
  }
  for (const auto id : gone)
    close_client(id, "peer gone");
}

void Publisher::close_all() noexcept {
  stop_listening();
  while (!clients_.empty())
    close_client(clients_.begin()->first, "daemon stopping");
}

std::size_t Publisher::watching() const noexcept {
  std::size_t n = 0;
  for (const auto& [id, c] : clients_)
    n += c->watching ? 1 : 0;
  return n;
}

bool Publisher::flushed() const noexcept {
  for (const auto& [id, c] : clients_)
    if (!c->queue.empty()) return false;
  return true;
}

std::uint64_t Publisher::dropped_total() const noexcept {
  std::uint64_t n = dropped_closed_;
  for (const auto& [id, c] : clients_)
    n += c->queue.dropped();
  return n;
}

void Publisher::set_settings(const PublisherSettings& s) {
  settings_ = s;
  for (auto& [id, c] : clients_)
    c->queue.set_limits(s.queue);
}

std::uint32_t Publisher::events_for(const Client& c) const noexcept {
  // EPOLLRDHUP is level-triggered: once the peer has shut down its side it would fire on every
  // wait, so it is only asked for while reading. EPOLLHUP and EPOLLERR always come.
  std::uint32_t ev = c.read_closed ? 0u : std::uint32_t{EPOLLIN | EPOLLRDHUP};
  if (c.out_armed) ev |= std::uint32_t{EPOLLOUT};
  return ev;
}

void Publisher::accept_on(Listener& l) {
  for (;;) {
    const int fd = ::accept4(l.fd.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK)
        log_->warn("accept: {}", std::error_code(errno, std::generic_category()).message());
      return;
    }
    Fd owned(fd);
    if (clients_.size() >= settings_.max_clients) {
      const std::string msg = error_line(
          fmt::format("too many clients (socket.max_clients = {})", settings_.max_clients));
      [[maybe_unused]] const auto n = ::send(fd, msg.data(), msg.size(), MSG_NOSIGNAL);
      log_->warn("refused a connection: {} clients already", clients_.size());
      continue;
    }
    auto c = std::make_unique<Client>();
    c->id = next_id_++;
    c->transport = l.transport;
    if (l.transport == Transport::kUnix) c->peer = peer_credentials(fd);
    c->queue.set_limits(settings_.queue);
    c->settings.frame = settings_.default_frame;
    c->fd = std::move(owned);
    const std::uint64_t id = c->id;
    Client& ref = *c;
    clients_.emplace(id, std::move(c));
    loop_.add(fd, events_for(ref), [this, id](std::uint32_t ev) { on_client_event(id, ev); });
    if (ref.peer) {
      log_->info("client {} connected (pid {}, uid {})", id, ref.peer->pid, ref.peer->uid);
    } else {
      log_->info("client {} connected ({})", id, l.transport == Transport::kTcp ? "tcp" : "unix");
    }
    send(ref, version_line(settings_.release), false);
    if (ref.dead) close_client(id, "peer gone");
  }
}

void Publisher::on_client_event(std::uint64_t id, std::uint32_t events) {
  const auto it = clients_.find(id);
  if (it == clients_.end()) return;
  Client& c = *it->second;
  if (events & EPOLLERR) return close_client(id, "socket error");
  // A backlogged client is read by its deferred resume(), within its budget.
  if ((events & (EPOLLIN | EPOLLRDHUP | EPOLLHUP)) && !c.read_closed && !c.backlogged) {
    if (!read_from(c)) return close_client(id, "protocol violation");
    if (clients_.find(id) == clients_.end()) return;
  }
  if ((events & EPOLLHUP) && c.read_closed) return close_client(id, "hang-up");
  if (events & EPOLLOUT) {
    if (!flush(c)) return close_client(id, "peer gone");
  }
  // A client that has said all it will say and wants no stream goes once its answers are out.
  if (finished(c)) close_client(id, "finished");
}

bool Publisher::finished(const Client& c) noexcept {
  return c.read_closed && !c.watching && c.queue.empty() && !c.backlogged;
}

bool Publisher::read_from(Client& c) {
  std::size_t budget = kLinesPerTurn;
  for (;;) {
    const std::uint64_t id = c.id;
    if (!handle_lines(c, budget)) return false;
    if (clients_.find(id) == clients_.end()) return true;
    if (budget == 0) {
      // Lines are left over: come back next turn, after the source and the other clients.
      if (!c.backlogged) {
        c.backlogged = true;
        loop_.defer([this, id] { resume(id); });
      }
      return true;
    }
    if (c.read_closed) return true;
    char chunk[8192];
    const ssize_t n = ::recv(c.fd.get(), chunk, sizeof(chunk), 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno == EAGAIN || errno == EWOULDBLOCK;
    }
    if (n == 0) {
      c.read_closed = true;
      loop_.modify(c.fd.get(), events_for(c));
      return true;
    }
    c.inbuf.append(chunk, static_cast<std::size_t>(n));
  }
}

bool Publisher::handle_lines(Client& c, std::size_t& budget) {
  std::size_t start = 0;
  const std::uint64_t id = c.id;
  while (budget > 0) {
    const auto nl = c.inbuf.find('\n', start);
    if (nl == std::string::npos) break;
    std::string_view line(c.inbuf.data() + start, nl - start);
    if (line.size() > kMaxLineBytes) {
      log_->warn("client {}: line of {} bytes (limit {}), closing", c.id, line.size(),
                 kMaxLineBytes);
      return false;
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    --budget;
    handle_line(c, line);
    if (clients_.find(id) == clients_.end()) return true;
    if (c.dead) return false;
    start = nl + 1;
  }
  c.inbuf.erase(0, start);
  // Only an unfinished line can be over-long here (whole lines were checked above).
  if (budget > 0 && c.inbuf.size() > kMaxLineBytes) {
    log_->warn("client {}: line longer than {} bytes, closing", c.id, kMaxLineBytes);
    return false;
  }
  return true;
}

void Publisher::resume(std::uint64_t id) {
  const auto it = clients_.find(id);
  if (it == clients_.end()) return;
  Client& c = *it->second;
  c.backlogged = false;
  if (!read_from(c)) return close_client(id, "protocol violation");
  if (clients_.find(id) == clients_.end()) return;
  if (c.dead) return close_client(id, "peer gone");
  if (finished(c)) close_client(id, "finished");
}

void Publisher::handle_line(Client& c, std::string_view line) {
  if (line.find_first_not_of(" \t") == std::string_view::npos) return;
  auto cmd = parse_command(line);
  if (!cmd) {
    send(c, error_line(cmd.error()), false);
    return;
  }
  if (is_control(*cmd)) {
    if (auto why = control_refusal(settings_.control, c.transport, c.peer)) {
      log_->warn("client {}: {}", c.id, *why);
      send(c, error_line(*why), false);
      return;
    }
    if (auto err = host_.control(*cmd)) {
      send(c, error_line(*err), false);
      return;
    }
    log_->info("client {}: control command applied", c.id);
    send(c, nlohmann::json{{"class", "ACK"}, {"cmd", command_name(*cmd)}}.dump() + "\n", false);
    return;
  }
  std::visit(Overloaded{
                 [&](const WatchCommand& w) {
                   if (!w.enable) {
                     c.watching = false;
                     send(c, watch_line(false, c.settings), false);
                     return;
                   }
                   StreamSettings s;
                   s.format = w.format.value_or(Format::kQuaternion);
                   s.encoding = w.encoding.value_or(Encoding::kJson);
                   s.rate_hz = w.rate_hz.value_or(0.0);
                   s.frame = w.frame.value_or(settings_.default_frame);
                   c.settings = s;
                   c.decimator = Decimator(s.rate_hz);
                   send(c, watch_line(true, s), false);
                   const bool was = c.watching;
                   c.watching = true;
                   if (!was) host_.on_watch();
                 },
                 [&](const PollCommand&) {
                   const auto& cur = host_.current();
                   if (!cur) {
                     send(c, error_line("poll: no sample yet"), false);
                     return;
                   }
                   send(c,
                        poll_answer(*cur, c.settings.format, c.settings.frame,
                                    host_.stale() ? client::kFlagStale : 0),
                        false);
                 },
                 [&](const StatusCommand&) {
                   nlohmann::json j = host_.status();
                   j["clients"] = clients_.size();
                   j["watching"] = watching();
                   j["dropped"] = c.queue.dropped();
                   j["dropped_all_clients"] = dropped_total();
                   send(c, j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                        false);
                 },
                 [&](const auto&) {},
             },
             *cmd);
}

void Publisher::send(Client& c, std::string record, bool droppable) {
  if (c.out_armed) {
    // The socket is full: behind what waits, sent on EPOLLOUT.
    if (!c.queue.push(std::move(record), droppable)) {
      log_->warn("client {}: sends commands without reading the answers, closing", c.id);
      c.dead = true;
    }
    return;
  }
  if (!c.queue.send(c.fd.get(), std::make_shared<const std::string>(std::move(record)),
                    droppable)) {
    c.dead = true;  // closed by the caller at a point where that is safe
    return;
  }
  arm_if_left(c);
}

void Publisher::arm_if_left(Client& c) {
  if (!c.queue.empty() && !c.out_armed) {
    c.out_armed = true;
    loop_.modify(c.fd.get(), events_for(c));
  }
}

bool Publisher::flush(Client& c) {
  if (!c.queue.write_to(c.fd.get())) return false;
  const bool want = !c.queue.empty();
  if (want != c.out_armed) {
    c.out_armed = want;
    loop_.modify(c.fd.get(), events_for(c));
  }
  return true;
}

void Publisher::publish(std::span<const Snapshot> batch) {
  // [sample][format][encoding][frame], encoded on first use.
  constexpr std::size_t kFormats = 4, kEncodings = 2, kFrames = 3;
  constexpr std::size_t kVariants = kFormats * kEncodings * kFrames;
  encoded_.assign(batch.size() * kVariants, nullptr);
  std::vector<std::uint64_t> gone;
  // One pass: each client gets its records and its write before the next client is looked
  // at, so the first clients do not wait for every queue to be filled.
  for (auto& [id, cp] : clients_) {
    Client& c = *cp;
    if (!c.watching) continue;
    const auto& s = c.settings;
    const std::size_t k =
        (static_cast<std::size_t>(s.format) * kEncodings + static_cast<std::size_t>(s.encoding)) *
            kFrames +
        static_cast<std::size_t>(s.frame);
    // All but the newest record join the queue; the newest goes out through
    // OutputQueue::send(), which writes a lone record to a client that keeps up by one send()
    // and otherwise the whole queue by one sendmsg().
    SharedRecord newest;
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!c.decimator.accept(batch[i].raw.t_ns)) continue;
      SharedRecord& r = encoded_[i * kVariants + k];
      if (!r)
        r = std::make_shared<const std::string>(
            encode_record(batch[i], s.format, s.encoding, s.frame));
      if (newest) c.queue.push(std::move(newest), true);
      newest = r;
    }
    if (!newest) continue;
    if (c.out_armed) {
      c.queue.push(std::move(newest), true);  // written on EPOLLOUT
      continue;
    }
    if (!c.queue.send(c.fd.get(), std::move(newest), true)) {
      gone.push_back(id);
      continue;
    }
    arm_if_left(c);
  }
  encoded_.clear();
  for (const auto id : gone)
    close_client(id, "peer gone");
}

void Publisher::close_client(std::uint64_t id, std::string_view why) {
  const auto it = clients_.find(id);
  if (it == clients_.end()) return;
  Client& c = *it->second;
  loop_.remove(c.fd.get());
  dropped_closed_ += c.queue.dropped();
  log_->info("client {} closed: {} ({} records dropped)", id, why, c.queue.dropped());
  clients_.erase(it);
}

}  // namespace quatd::daemon
