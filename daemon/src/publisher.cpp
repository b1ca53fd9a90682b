// SPDX-License-Identifier: MIT
// Each sample is encoded at most once per (format, encoding, frame) however many clients ask
// for it, into one buffer that every such client's queue shares; each client is written right
// after its records of a batch are queued (one write per client per batch), so an idle client
// sees its record without waiting for another loop turn, and only a full socket leaves bytes
// queued (then EPOLLOUT is armed until the queue is empty). Rings are written before the sockets
// (a ring costs a copy into its slot, however many read it) and one FUTEX_WAKE per ring per
// batch wakes whoever waits on it.
#include "quatd/daemon/publisher.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/epoll.h>
#include <sys/socket.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <system_error>
#include <utility>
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

// publish()'s encodings of a sample: [format][encoding][frame][body], encoded on first use.
constexpr std::size_t kFormats = 4, kEncodings = 2, kFrames = 3, kBodies = 2;
constexpr std::size_t kVariants = kFormats * kEncodings * kFrames * kBodies;
// Each dimension is its enum's size: a new enumerator that is not counted here would index
// past a sample's variants.
static_assert(static_cast<std::size_t>(Format::kRaw) + 1 == kFormats);
static_assert(static_cast<std::size_t>(Encoding::kBinary) + 1 == kEncodings);
static_assert(static_cast<std::size_t>(EarthFrame::kNwu) + 1 == kFrames);
static_assert(static_cast<std::size_t>(BodyFrame::kFrd) + 1 == kBodies);

std::size_t variant_index(const StreamSettings& s) noexcept {
  return ((static_cast<std::size_t>(s.format) * kEncodings + static_cast<std::size_t>(s.encoding)) *
              kFrames +
          static_cast<std::size_t>(s.frame)) *
             kBodies +
         static_cast<std::size_t>(s.body);
}

// What makes two shm watches share a ring: everything that shapes their records (triggers go
// over the socket).
StreamSettings ring_key(StreamSettings s) noexcept {
  s.triggers = false;
  return s;
}

}  // namespace

Publisher::Publisher(EventLoop& loop, PublisherHost& host, PublisherSettings settings,
                     std::shared_ptr<spdlog::logger> log)
    : loop_(loop), host_(host), settings_(std::move(settings)), log_(std::move(log)) {}

Publisher::~Publisher() {
  close_all();
}

void Publisher::add_listener(Fd listener, Transport transport) {
  set_nonblocking(listener.get());
  auto l = std::make_unique<Listener>(Listener{std::move(listener), transport, std::nullopt});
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
  end_streams_where(
      reason, [](const Client&) { return true; }, false);
}

void Publisher::end_streams_of(std::size_t source, std::string_view reason) {
  end_streams_where(
      reason, [source](const Client& c) { return c.source == source; }, true);
}

void Publisher::end_streams_where(std::string_view reason,
                                  const std::function<bool(const Client&)>& which,
                                  bool stop_watching) {
  const std::string line =
      nlohmann::json{{"class", "END"}, {"reason", std::string(reason)}}.dump() + "\n";
  std::vector<std::uint64_t> gone, done;
  for (auto& [id, c] : clients_) {
    if (!c->watching || !which(*c)) continue;
    send(*c, line, false);
    if (stop_watching) {
      c->watching = false;
      leave_ring(*c);
    }
    if (c->dead) {
      gone.push_back(id);
    } else if (finished(*c)) {
      done.push_back(id);  // half-closed, its END written: nothing more for it
    }
  }
  for (const auto id : gone)
    close_client(id, "peer gone");
  for (const auto id : done)
    close_client(id, "finished");
}

void Publisher::publish_trigger(std::string_view name, std::uint64_t seq, std::int64_t t_ns,
                                const tl::expected<Snapshot, std::string>& at) {
  std::vector<std::uint64_t> gone;
  for (auto& [id, c] : clients_) {
    if (!c->watching || !c->settings.triggers) continue;
    // Like a record, a trigger is among the oldest a slow client loses, never a reason to
    // close it.
    // Edges are matched with the first source's orientation.
    EncodeOptions o = encode_options(c->settings, 0, host_.now_ns());
    o.source = label(0);
    send(*c, trigger_record(name, seq, t_ns, at, o), true);
    if (c->dead) gone.push_back(id);
  }
  for (const auto id : gone)
    close_client(id, "peer gone");
}

void Publisher::publish_line(std::size_t source, const std::string& line) {
  std::vector<std::uint64_t> gone;
  for (auto& [id, c] : clients_) {
    if (!c->watching || c->source != source) continue;
    send(*c, line, true);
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

std::string_view Publisher::label(std::size_t source) const noexcept {
  return source < settings_.source_labels.size() ? std::string_view(settings_.source_labels[source])
                                                 : std::string_view();
}

EncodeOptions Publisher::options_for(const Client& c, std::uint16_t extra_flags,
                                     std::int64_t publish_ns) const {
  EncodeOptions o = encode_options(c.settings, extra_flags, publish_ns);
  o.source = label(c.source);
  return o;
}

void Publisher::set_settings(const PublisherSettings& s) {
  settings_ = s;
  for (auto& [id, c] : clients_)
    c->queue.set_limits(s.queue);
}

std::uint32_t Publisher::events_for(const Client& c) const noexcept {
  // EPOLLRDHUP is level-triggered: once the peer has shut down its side it would fire on every
  // wait, so it is only asked for while reading. EPOLLHUP and EPOLLERR always come.
  // A throttled client is not read, so its readable socket must not wake every turn.
  std::uint32_t ev = c.read_closed || c.throttled ? 0u : std::uint32_t{EPOLLIN | EPOLLRDHUP};
  if (c.out_armed) ev |= std::uint32_t{EPOLLOUT};
  return ev;
}

void Publisher::accept_on(Listener& l) {
  for (;;) {
    sockaddr_storage addr{};
    socklen_t addr_len = sizeof(addr);
    const int fd = ::accept4(l.fd.get(), reinterpret_cast<sockaddr*>(&addr), &addr_len,
                             SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      const int err = errno;
      if (err == EINTR || err == ECONNABORTED) continue;
      if (err == EAGAIN || err == EWOULDBLOCK) return;
      const std::int64_t now = host_.now_ns();
      if (err == EMFILE || err == ENFILE || err == ENOBUFS || err == ENOMEM) {
        // The connection stays in the backlog; retrying at once would spin until a
        // descriptor frees up.
        loop_.remove(l.fd.get());
        l.paused_until_ns = now + kAcceptPauseNs;
        warn_limited(*log_, accept_log_, now, "accept: {}; not accepting for {} ms",
                     std::error_code(err, std::generic_category()).message(),
                     kAcceptPauseNs / 1'000'000);
      } else {
        warn_limited(*log_, accept_log_, now, "accept: {}",
                     std::error_code(err, std::generic_category()).message());
      }
      return;
    }
    Fd owned(fd);
    std::optional<PeerCredentials> peer;
    std::string peer_key;
    if (l.transport == Transport::kUnix) {
      peer = peer_credentials(fd);
      if (peer) peer_key = fmt::format("uid:{}", peer->uid);
    } else if (addr.ss_family == AF_INET) {
      char text[INET_ADDRSTRLEN] = {};
      ::inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(&addr)->sin_addr, text,
                  sizeof(text));
      peer_key = fmt::format("tcp:{}", text);
    }
    if (auto why = admission(l.transport, peer_key)) {
      const std::string msg = error_line(*why);
      [[maybe_unused]] const auto n = ::send(fd, msg.data(), msg.size(), MSG_NOSIGNAL);
      warn_limited(*log_, refused_log_, host_.now_ns(), "refused a connection: {}", *why);
      continue;
    }
    auto c = std::make_unique<Client>();
    c->id = next_id_++;
    c->transport = l.transport;
    c->peer = peer;
    c->peer_key = std::move(peer_key);
    c->connected_ns = host_.now_ns();
    c->tokens_ns = c->connected_ns;
    c->queue.set_limits(settings_.queue);
    c->settings.frame = settings_.default_frame;
    c->settings.body = settings_.default_body;
    c->fd = std::move(owned);
    const std::uint64_t id = c->id;
    Client& ref = *c;
    clients_.emplace(id, std::move(c));
    loop_.add(fd, events_for(ref), [this, id](std::uint32_t ev) { on_client_event(id, ev); });
    if (ref.peer) {
      log_->debug("client {} connected (pid {}, uid {})", id, ref.peer->pid, ref.peer->uid);
    } else {
      log_->debug("client {} connected ({})", id, l.transport == Transport::kTcp ? "tcp" : "unix");
    }
    send(ref, version_line(settings_.release), false);
    if (ref.dead) close_client(id, "peer gone");
  }
}

std::optional<std::string> Publisher::admission(Transport transport,
                                                const std::string& peer_key) const {
  const std::size_t all = clients_.size();
  if (all >= settings_.max_clients)
    return fmt::format("too many clients (socket.max_clients = {})", settings_.max_clients);
  if (transport == Transport::kTcp) {
    std::size_t tcp = 0;
    for (const auto& [id, c] : clients_)
      tcp += c->transport == Transport::kTcp ? 1 : 0;
    if (tcp >= settings_.max_tcp_clients)
      return fmt::format("too many TCP clients (socket.max_tcp_clients = {})",
                         settings_.max_tcp_clients);
    if (all + settings_.reserved_local_clients >= settings_.max_clients)
      return fmt::format(
          "too many clients for TCP (the last socket.reserved_local_clients = {} of "
          "socket.max_clients = {} are kept for local clients)",
          settings_.reserved_local_clients, settings_.max_clients);
  }
  if (settings_.max_clients_per_peer > 0 && !peer_key.empty()) {
    std::size_t same = 0;
    for (const auto& [id, c] : clients_)
      same += c->peer_key == peer_key ? 1 : 0;
    if (same >= settings_.max_clients_per_peer)
      return fmt::format("too many connections from {} (socket.max_clients_per_peer = {})",
                         peer_key, settings_.max_clients_per_peer);
  }
  return std::nullopt;
}

void Publisher::tick() {
  const std::int64_t now = host_.now_ns();
  for (auto& l : listeners_) {
    if (!l->paused_until_ns || now < *l->paused_until_ns) continue;
    l->paused_until_ns.reset();
    Listener* raw = l.get();
    loop_.add(raw->fd.get(), EPOLLIN, [this, raw](std::uint32_t) { accept_on(*raw); });
    accept_on(*raw);
  }
  std::vector<std::uint64_t> expired, refilled;
  for (auto& [id, cp] : clients_) {
    Client& c = *cp;
    if (timed_out(c, now)) {
      expired.push_back(id);
      continue;
    }
    if (!c.throttled) continue;
    refill(c, now);
    if (c.tokens >= 1.0) refilled.push_back(id);
  }
  for (const auto id : expired) {
    warn_limited(*log_, timeout_log_, now,
                 "client {}: no complete command line within {} s, closing", id,
                 static_cast<double>(settings_.line_timeout_ns) * 1e-9);
    close_client(id, "line timeout");
  }
  for (const auto id : refilled) {
    const auto it = clients_.find(id);
    if (it == clients_.end()) continue;
    it->second->throttled = false;
    loop_.modify(it->second->fd.get(), events_for(*it->second));
    resume(id);
  }
}

bool Publisher::timed_out(const Client& c, std::int64_t now_ns) const noexcept {
  const std::int64_t limit = settings_.line_timeout_ns;
  if (limit <= 0) return false;
  if (!c.sent_command && !c.read_closed && now_ns - c.connected_ns >= limit) return true;
  return c.partial_since_ns && now_ns - *c.partial_since_ns >= limit;
}

void Publisher::refill(Client& c, std::int64_t now_ns) const noexcept {
  if (now_ns > c.tokens_ns) {
    c.tokens = std::min(kCommandBurst, c.tokens + static_cast<double>(now_ns - c.tokens_ns) * 1e-9 *
                                                      kCommandsPerSecond);
  }
  c.tokens_ns = now_ns;
}

void Publisher::note_partial(Client& c) const {
  // Complete lines left over are waiting for us (budget, rate), not for the peer.
  if (c.inbuf.empty() || c.inbuf.find('\n') != std::string::npos) {
    c.partial_since_ns.reset();
  } else if (!c.partial_since_ns) {
    c.partial_since_ns = host_.now_ns();
  }
}

void Publisher::on_client_event(std::uint64_t id, std::uint32_t events) {
  const auto it = clients_.find(id);
  if (it == clients_.end()) return;
  Client& c = *it->second;
  if (events & EPOLLERR) return close_client(id, "socket error");
  // A backlogged client is read by its deferred resume(), within its budget.
  if ((events & (EPOLLIN | EPOLLRDHUP | EPOLLHUP)) && !c.read_closed && !c.backlogged &&
      !c.throttled) {
    if (!read_from(c)) return close_client(id, "protocol violation");
    if (clients_.find(id) == clients_.end()) return;
  }
  // A throttled peer that hung up entirely can no longer take its answers.
  if ((events & EPOLLHUP) && (c.read_closed || c.throttled)) return close_client(id, "hang-up");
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
  refill(c, host_.now_ns());
  if (lines_turn_ != loop_.turn()) {
    lines_turn_ = loop_.turn();
    lines_this_turn_ = 0;
  }
  // Whole tokens only, within this client's and every client's share of the turn; what the
  // lines use is taken off on every way out.
  const std::size_t turn_left = kLinesPerTurnAll - lines_this_turn_;
  const auto allowed = std::min(
      static_cast<std::size_t>(std::min(c.tokens, static_cast<double>(kLinesPerTurn))), turn_left);
  std::size_t budget = allowed;
  const auto spend = [this, &c, &budget, allowed] {
    c.tokens -= static_cast<double>(allowed - budget);
    lines_this_turn_ += allowed - budget;
  };
  for (;;) {
    const std::uint64_t id = c.id;
    if (!handle_lines(c, budget)) return false;
    if (clients_.find(id) == clients_.end()) return true;
    if (budget == 0) {
      spend();
      if (c.tokens < 1.0) {
        // Over its command rate: the rest waits, unread, until tick() has tokens for it.
        c.throttled = true;
        loop_.modify(c.fd.get(), events_for(c));
      } else if (!c.backlogged) {
        // Lines are left over: come back next turn, after the source and the other clients.
        c.backlogged = true;
        loop_.defer([this, id] { resume(id); });
      }
      return true;
    }
    if (c.read_closed) {
      spend();
      return true;
    }
    char chunk[8192];
    const ssize_t n = ::recv(c.fd.get(), chunk, sizeof(chunk), 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      spend();
      return errno == EAGAIN || errno == EWOULDBLOCK;
    }
    if (n == 0) {
      spend();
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
    // The trailing '\r' is not part of the line, so it does not count towards the limit.
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.size() > kMaxLineBytes) {
      warn_limited(*log_, overlong_log_, host_.now_ns(),
                   "client {}: line of {} bytes (limit {}), closing", c.id, line.size(),
                   kMaxLineBytes);
      return false;
    }
    --budget;
    if (line.find_first_not_of(" \t") != std::string_view::npos) c.sent_command = true;
    handle_line(c, line);
    if (clients_.find(id) == clients_.end()) return true;
    if (c.dead) return false;
    start = nl + 1;
  }
  c.inbuf.erase(0, start);
  note_partial(c);
  // Only an unfinished line can be over-long here (whole lines were checked above); one more
  // byte may be the '\r' of a line of exactly the limit.
  if (budget > 0 && c.inbuf.size() > kMaxLineBytes + 1) {
    warn_limited(*log_, overlong_log_, host_.now_ns(),
                 "client {}: line longer than {} bytes, closing", c.id, kMaxLineBytes);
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
    log_->debug("client {}: refused a command: {}", c.id, cmd.error());
    send(c, error_line(cmd.error()), false);
    return;
  }
  log_->debug("client {}: {}", c.id, command_name(*cmd));
  if (is_control(*cmd)) {
    if (auto why = control_refusal(settings_.control, c.transport, c.peer)) {
      warn_limited(*log_, c.refusal_log, host_.now_ns(), "client {}: {}", c.id, *why);
      send(c, error_line(*why), false);
      return;
    }
    if (auto err = host_.control(*cmd, c.source)) {
      send(c, error_line(*err), false);
      return;
    }
    log_->info("client {}: control command applied", c.id);
    send(c, nlohmann::json{{"class", "ACK"}, {"cmd", command_name(*cmd)}}.dump() + "\n", false);
    return;
  }
  std::visit(
      Overloaded{
          [&](const WatchCommand& w) {
            if (!w.enable) {
              c.watching = false;
              leave_ring(c);
              send(c, watch_line(false, c.settings), false);
              return;
            }
            std::size_t source = 0;
            if (w.source) {
              const auto found = host_.find_source(*w.source);
              if (!found) {
                send(c, error_line(found.error()), false);
                return;
              }
              source = *found;
            }
            start_watch(c, w, source);
          },
          [&](const PollCommand&) {
            const auto& cur = host_.current(c.source);
            if (!cur) {
              send(c, error_line("poll: no sample yet"), false);
              return;
            }
            send(c,
                 poll_answer(*cur,
                             options_for(c,
                                         host_.stale(c.source) ? std::uint16_t{client::kFlagStale}
                                                               : std::uint16_t{0},
                                         host_.now_ns())),
                 false);
          },
          [&](const GetCommand& g) {
            const auto& st = c.settings;
            if (st.format == Format::kRaw) {
              send(c, error_line("get: the raw format has no orientation (watch another format)"),
                   false);
              return;
            }
            const History& h = host_.history(c.source);
            const auto snap = g.utc ? h.at_utc(g.at_ns) : h.at(g.at_ns);
            if (!snap) {
              send(c, error_line(snap.error()), false);
              return;
            }
            send(c, get_answer(*snap, options_for(c, 0, host_.now_ns())), false);
          },
          [&](const StatusCommand&) {
            nlohmann::json j = host_.status();
            j["clients"] = clients_.size();
            j["watching"] = watching();
            j["shm_rings"] = rings_.size();
            j["dropped"] = c.queue.dropped();
            j["dropped_all_clients"] = dropped_total();
            send(c, j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n", false);
          },
          [&](const auto&) {},
      },
      *cmd);
}

void Publisher::start_watch(Client& c, const WatchCommand& w, std::size_t source) {
  StreamSettings s;
  s.format = w.format.value_or(Format::kQuaternion);
  s.encoding = w.encoding.value_or(Encoding::kJson);
  s.rate_hz = w.rate_hz.value_or(0.0);
  s.frame = w.frame.value_or(settings_.default_frame);
  s.body = w.body.value_or(settings_.default_body);
  s.triggers = w.triggers;
  s.extras = w.extras;
  s.transport = w.transport;
  std::string answer;
  Fd ring_fd;
  if (s.transport == StreamTransport::kShm) {
    if (c.transport != Transport::kUnix) {
      send(c,
           error_line("watch: transport 'shm' is for local clients on the Unix socket (the "
                      "ring's descriptor is passed over it), not over TCP"),
           false);
      return;
    }
    Ring* ring = nullptr;
    try {
      ring = &ring_for(source, s);
    } catch (const std::exception& e) {
      warn_limited(*log_, ring_log_, host_.now_ns(), "client {}: no shared-memory ring: {}", c.id,
                   e.what());
      send(c, error_line(fmt::format("watch: cannot make the shared-memory ring: {}", e.what())),
           false);
      return;
    }
    // The queue closes its copy once the peer has it (the ring may be gone by then).
    ring_fd = Fd(::fcntl(ring->writer.memfd(), F_DUPFD_CLOEXEC, 0));
    if (!ring_fd.valid()) {
      const std::string why = std::error_code(errno, std::generic_category()).message();
      if (ring->readers == 0) leave_ring_of(*ring);
      send(c, error_line(fmt::format("watch: cannot pass the shared-memory ring: {}", why)), false);
      return;
    }
    // Counted before the client leaves its old ring, which may be this one.
    ++ring->readers;
    leave_ring(c);
    c.ring = ring;
    const auto& g = ring->writer.geometry();
    answer = watch_line(s, label(source),
                        RingDescription{g.slot_count, g.slot_size, g.frame_size,
                                        static_cast<std::uint32_t>(client::kRingHeaderSize),
                                        client::kRingVersion, ring->writer.written()});
  } else {
    leave_ring(c);
    answer = watch_line(true, s, label(source));
  }
  c.settings = s;
  c.source = source;
  c.decimator = Decimator(s.rate_hz);
  log_->debug("client {}: streaming {}", c.id,
              std::string_view(answer).substr(0, answer.size() - 1));
  send(c, std::move(answer), false, std::move(ring_fd));
  const bool was = c.watching;
  c.watching = true;
  if (!was) host_.on_watch();
}

Publisher::Ring& Publisher::ring_for(std::size_t source, const StreamSettings& s) {
  const StreamSettings key = ring_key(s);
  for (auto& r : rings_)
    if (r->source == source && r->settings == key) return *r;
  // Every frame of a stream has the same size, which the one encoder gives.
  const std::size_t frame_size = encode_record(Snapshot{}, encode_options(key)).size();
  const std::uint32_t slot_size = client::ring_geometry(frame_size, 2).slot_size;
  const auto slots = static_cast<std::uint32_t>(std::bit_floor(kRingBytes / slot_size));
  rings_.push_back(std::unique_ptr<Ring>(
      new Ring{source, key, Decimator(key.rate_hz), client::ShmRingWriter(frame_size, slots), 0}));
  log_->debug("shared-memory ring for source {}: {} slots of {} bytes", source, slots, slot_size);
  return *rings_.back();
}

void Publisher::leave_ring(Client& c) noexcept {
  Ring* r = std::exchange(c.ring, nullptr);
  if (r && --r->readers == 0) leave_ring_of(*r);
}

void Publisher::leave_ring_of(Ring& r) noexcept {
  // Its readers (this client's mapping, if it still has one) see the end; the memory lives on
  // until the last of them unmaps it.
  r.writer.end();
  std::erase_if(rings_, [&r](const std::unique_ptr<Ring>& p) { return p.get() == &r; });
}

void Publisher::publish_rings(std::span<const Snapshot> batch, std::int64_t publish_ns,
                              std::size_t source) {
  const std::string_view source_label = label(source);
  for (auto& rp : rings_) {
    Ring& r = *rp;
    if (r.source != source) continue;
    bool wrote = false;
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!r.decimator.accept(batch[i].raw.t_ns)) continue;
      const SharedRecord rec = encoded_for(i, batch[i], r.settings, publish_ns, source_label);
      if (!r.writer.write({reinterpret_cast<const std::uint8_t*>(rec->data()), rec->size()})) {
        warn_limited(*log_, ring_log_, publish_ns,
                     "shared-memory ring: a {}-byte record for {}-byte slots", rec->size(),
                     r.writer.geometry().frame_size);
        continue;
      }
      wrote = true;
    }
    if (wrote) r.writer.wake();
  }
}

SharedRecord Publisher::encoded_for(std::size_t sample, const Snapshot& snap,
                                    const StreamSettings& s, std::int64_t publish_ns,
                                    std::string_view source_label) {
  if (s.extras != 0) return encoded_with_extras(sample, snap, s, publish_ns, source_label);
  SharedRecord& r = encoded_[sample * kVariants + variant_index(s)];
  if (!r) {
    EncodeOptions o = encode_options(s);
    o.source = source_label;
    r = std::make_shared<const std::string>(encode_record(snap, o));
  }
  return r;
}

void Publisher::send(Client& c, std::string record, bool droppable, Fd attached) {
  if (c.out_armed) {
    // The socket is full: behind what waits, sent on EPOLLOUT.
    if (!c.queue.push(std::make_shared<const std::string>(std::move(record)), droppable,
                      std::move(attached))) {
      warn_limited(*log_, unread_log_, host_.now_ns(),
                   "client {}: sends commands without reading the answers, closing", c.id);
      c.dead = true;
    }
    return;
  }
  if (!c.queue.send(c.fd.get(), std::make_shared<const std::string>(std::move(record)), droppable,
                    std::move(attached))) {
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
  publish(batch, host_.now_ns());
}

SharedRecord Publisher::encoded_with_extras(std::size_t sample, const Snapshot& snap,
                                            const StreamSettings& s, std::int64_t publish_ns,
                                            std::string_view source_label) {
  // Few clients ask for extras, in few combinations: a short list searched in order.
  for (const auto& e : encoded_extras_)
    if (e.sample == sample && e.settings == s) return e.record;
  EncodeOptions o = encode_options(s, 0, publish_ns);
  o.source = source_label;
  auto r = std::make_shared<const std::string>(encode_record(snap, o));
  encoded_extras_.push_back({sample, s, r});
  return r;
}

void Publisher::publish(std::span<const Snapshot> batch, std::int64_t publish_ns,
                        std::size_t source) {
  const std::string_view source_label = label(source);
  encoded_.assign(batch.size() * kVariants, nullptr);
  publish_rings(batch, publish_ns, source);
  // When every connection reads through a ring there is no socket to write: 100 ring readers
  // must not cost 100 visits per sample.
  std::size_t ring_readers = 0;
  for (const auto& r : rings_)
    ring_readers += r->readers;
  if (ring_readers == clients_.size()) {
    encoded_.clear();
    encoded_extras_.clear();
    return;
  }
  std::vector<std::uint64_t> gone;
  // One pass: each client gets its records and its write before the next client is looked
  // at, so the first clients do not wait for every queue to be filled.
  for (auto& [id, cp] : clients_) {
    Client& c = *cp;
    if (!c.watching || c.source != source || c.ring) continue;
    // All but the newest record join the queue; the newest goes out through
    // OutputQueue::send(), which writes a lone record to a client that keeps up by one send()
    // and otherwise the whole queue by one sendmsg().
    SharedRecord newest;
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!c.decimator.accept(batch[i].raw.t_ns)) continue;
      if (newest) c.queue.push(std::move(newest), true);
      newest = encoded_for(i, batch[i], c.settings, publish_ns, source_label);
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
  encoded_extras_.clear();
  for (const auto id : gone)
    close_client(id, "peer gone");
}

void Publisher::close_client(std::uint64_t id, std::string_view why) {
  const auto it = clients_.find(id);
  if (it == clients_.end()) return;
  Client& c = *it->second;
  loop_.remove(c.fd.get());
  leave_ring(c);
  dropped_closed_ += c.queue.dropped();
  // Debug, not info: connections come and go as fast as peers make them, and the journal must
  // not be driven by them. Dropped records are worth a word at info.
  if (c.queue.dropped() > 0) {
    log_->info("client {} closed: {} ({} records dropped)", id, why, c.queue.dropped());
  } else {
    log_->debug("client {} closed: {}", id, why);
  }
  clients_.erase(it);
}

}  // namespace quatd::daemon
