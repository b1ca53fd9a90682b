// SPDX-License-Identifier: MIT
// The loop never blocks except in epoll_wait: the source is stepped only when due, every
// socket is non-blocking, and the drain at exit is bounded by daemon.drain_timeout_s. A
// replay at speed=0 simply has a deadline that is always due, and the loop still turns
// between its batches, so clients are served while it runs.
#include "quatd/daemon/daemon.hpp"

#include <signal.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <cerrno>
#include <numbers>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "quatd/client/binary_frame.hpp"
#include "quatd/client/record.hpp"
#include "quatd/daemon/bias_store.hpp"
#include "quatd/daemon/listeners.hpp"

namespace quatd::daemon {
namespace {

constexpr std::int64_t kHousekeepingPeriodNs = 100'000'000;  // 10 Hz
constexpr std::int64_t kStatusPeriodNs = 1'000'000'000;
constexpr std::int64_t kRateWindowNs = 1'000'000'000;
constexpr std::size_t kBatchReserve = 4096;

Fd make_timer() {
  Fd fd(::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC));
  if (!fd.valid()) throw RuntimeError("timerfd_create failed");
  return fd;
}

void drain_fd(int fd) {
  std::uint64_t v = 0;
  while (::read(fd, &v, sizeof(v)) > 0) {
  }
}

PublisherSettings publisher_settings(const Config& c, const std::string& release) {
  PublisherSettings s;
  s.queue = c.queue;
  s.default_frame = c.default_frame;
  s.default_body = c.default_body;
  s.max_clients = c.max_clients;
  s.max_tcp_clients = c.max_tcp_clients;
  s.reserved_local_clients = c.reserved_local_clients;
  s.max_clients_per_peer = c.max_clients_per_peer;
  s.line_timeout_ns = static_cast<std::int64_t>(c.line_timeout_s * 1e9);
  s.control = c.control;
  s.release = release;
  return s;
}

/// `redundant`: the redundant output's name, nullptr without one.
std::vector<std::string> source_labels(const std::vector<std::unique_ptr<SourceChannel>>& chs,
                                       const std::string* redundant) {
  std::vector<std::string> labels;
  // One source: no "source" field, records stay as they always were.
  if (chs.size() > 1)
    for (const auto& ch : chs)
      labels.push_back(ch->name);
  if (redundant) labels.push_back(*redundant);
  return labels;
}

const Calibration& calibration_of(const Config& c, std::size_t i) {
  return i < c.sources.size() ? c.sources[i].calibration : c.calibration;
}

}  // namespace

double SourceChannel::input_rate_hz() const {
  if (rate_window.size() < 2) return 0.0;
  const auto& [t0, n0] = rate_window.front();
  const auto& [t1, n1] = rate_window.back();
  if (t1 <= t0) return 0.0;
  return static_cast<double>(n1 - n0) / (static_cast<double>(t1 - t0) * 1e-9);
}

Daemon::Daemon(DaemonParts parts)
    : parts_(std::move(parts)), config_(parts_.config), log_(parts_.log) {
  if (parts_.sources.empty()) throw RuntimeError("no source");
  for (std::size_t i = 0; i < parts_.sources.size(); ++i) {
    if (!parts_.sources[i].source)
      throw RuntimeError(fmt::format("source {}: not opened", parts_.sources[i].name));
    auto ch = std::make_unique<SourceChannel>(std::move(parts_.sources[i]),
                                              calibration_of(config_, i), config_.filter);
    ch->index = i;
    ch->pipeline.set_declination_deg(config_.declination_deg);
    ch->description = ch->source->describe();
    channels_.push_back(std::move(ch));
  }
  parts_.sources.clear();
  if (config_.redundant) {
    redundant_.emplace(*config_.redundant);
    redundant_->member_of_channel.resize(channels_.size());
    for (std::size_t i = 0; i < channels_.size(); ++i)
      redundant_->member_of_channel[i] = redundant_->logic.member_of(channels_[i]->name);
  }
  PublisherSettings settings = publisher_settings(config_, parts_.release);
  settings.source_labels =
      source_labels(channels_, redundant_ ? &redundant_->logic.settings().name : nullptr);
  publisher_ = std::make_unique<Publisher>(loop_, *this, std::move(settings),
                                           parts_.publisher_log ? parts_.publisher_log : log_);
  batch_.reserve(kBatchReserve);
  open_listeners();

  for (auto& chp : channels_) {
    SourceChannel* ch = chp.get();
    loop_.add(ch->timer.fd(), EPOLLIN, [this, ch](std::uint32_t) {
      ch->timer.expired();
      step_source(*ch);
    });
    loop_.add(ch->flush_timer.fd(), EPOLLIN, [this, ch](std::uint32_t) { on_flush_timer(*ch); });
  }
  housekeeping_timer_ = make_timer();
  loop_.add(housekeeping_timer_.get(), EPOLLIN, [this](std::uint32_t) {
    drain_fd(housekeeping_timer_.get());
    housekeeping();
  });
  stop_event_ = Fd(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  loop_.add(stop_event_.get(), EPOLLIN, [this](std::uint32_t) {
    drain_fd(stop_event_.get());
    begin_drain("stop requested");
  });
  triggers_ = TriggerQueue(parts_.triggers.size());
  trigger_failed_.assign(parts_.triggers.size(), false);
  for (std::size_t i = 0; i < parts_.triggers.size(); ++i)
    loop_.add(parts_.triggers[i].line->fd(), EPOLLIN,
              [this, i](std::uint32_t) { on_trigger_line(i); });
  if (parts_.handle_signals) {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGHUP);
    signal_fd_ = Fd(::signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC));
    if (!signal_fd_.valid()) throw RuntimeError("signalfd failed");
    loop_.add(signal_fd_.get(), EPOLLIN, [this](std::uint32_t) { on_signal(); });
  }
  for (std::size_t i = 0; i < channels_.size(); ++i)
    load_bias(*channels_[i], i);
}

std::optional<Daemon::StateFile> Daemon::state_file(const SourceChannel& ch, std::size_t i) const {
  std::string file = state_file_of(config_, i);
  if (file.empty()) return std::nullopt;
  return StateFile{std::move(file), log_prefix(ch)};
}

void Daemon::load_bias(SourceChannel& ch, std::size_t i) {
  const auto state = state_file(ch, i);
  if (!state) return;
  const auto& [file, who] = *state;
  if (config_.bias_policy != BiasPolicy::kTrust) {
    log_->info("{}state.bias_policy = relearn: not loading {}", who, file);
    return;
  }
  try {
    if (auto b = load_gyro_bias(file)) {
      ch.pipeline.set_gyro_bias(*b);
      log_->info("{}gyro bias from {}: {:+.6f} {:+.6f} {:+.6f} rad/s", who, file, b->x, b->y, b->z);
    } else {
      log_->info("{}no saved gyro bias at {}; learning from zero", who, file);
    }
  } catch (const std::exception& e) {
    log_->warn("{}ignoring saved gyro bias: {}", who, e.what());
  }
  if (!config_.filter.mag_calibration) return;
  try {
    const auto m = load_mag_calibration(file);
    const Calibration& base = ch.pipeline.calibration();
    if (!m) {
      log_->info("{}no saved online calibration at {}; learning it from the motion", who, file);
    } else if (m->base_hard_iron != base.mag_hard_iron || m->base_soft_iron != base.mag_soft_iron) {
      // Learned on top of another file calibration: it corrects what that one left.
      log_->warn(
          "{}saved online calibration ignored: it was learned over another magnetometer "
          "calibration than the one in force",
          who);
    } else {
      ch.pipeline.set_mag_calibration(m->snapshot);
      const fusion::Vec3 b = ch.pipeline.filter().state().mag_cal.hard_iron();
      log_->info("{}online calibration from {}: hard iron {:+.2f} {:+.2f} {:+.2f} µT", who, file,
                 b.x, b.y, b.z);
    }
  } catch (const std::exception& e) {
    log_->warn("{}ignoring saved online calibration: {}", who, e.what());
  }
}

std::optional<SavedMagCalibration> Daemon::mag_calibration_to_save(const SourceChannel& ch) const {
  const auto snapshot = ch.pipeline.filter().mag_calibration();
  if (!snapshot) return std::nullopt;
  const Calibration& base = ch.pipeline.calibration();
  return SavedMagCalibration{*snapshot, base.mag_hard_iron, base.mag_soft_iron};
}

Daemon::~Daemon() {
  publisher_.reset();
  if (!own_socket_path_.empty()) ::unlink(own_socket_path_.c_str());
}

void Daemon::open_listeners() {
  const auto& s = parts_.sockets;
  for (const int fd : s.other) {
    log_->warn("ignoring activated socket fd {} (not a Unix or TCP stream listener)", fd);
    ::close(fd);
  }
  if (!s.unix_fds.empty() || !s.tcp_fds.empty()) {
    for (const int fd : s.unix_fds)
      publisher_->add_listener(Fd(fd), Transport::kUnix);
    for (const int fd : s.tcp_fds)
      publisher_->add_listener(Fd(fd), Transport::kTcp);
    log_->info("socket activation: {} Unix and {} TCP listeners from systemd", s.unix_fds.size(),
               s.tcp_fds.size());
    return;
  }
  publisher_->add_listener(
      listen_unix(config_.socket_path, config_.socket_mode, config_.socket_group),
      Transport::kUnix);
  own_socket_path_ = config_.socket_path;
  log_->info("listening on {} (mode {:04o})", config_.socket_path, config_.socket_mode);
  if (!config_.listen.empty()) {
    publisher_->add_listener(listen_tcp(config_.listen), Transport::kTcp);
    log_->info("listening on TCP {}", config_.listen);
  }
}

void Daemon::request_stop() noexcept {
  const std::uint64_t one = 1;
  [[maybe_unused]] const auto n = ::write(stop_event_.get(), &one, sizeof(one));
}

int Daemon::run() {
  started_ns_ = parts_.clock->now_ns();
  last_status_ns_ = started_ns_;
  set_timerfd(housekeeping_timer_.get(), started_ns_ + kHousekeepingPeriodNs,
              kHousekeepingPeriodNs);
  for (const auto& ch : channels_) {
    if (several()) {
      log_->info("source {}: {}", ch->name, ch->description);
    } else {
      log_->info("source {}", ch->description);
    }
  }
  if (config_.wait_clients > 0) {
    log_->info("waiting for {} client(s) to watch before starting the source",
               config_.wait_clients);
    parts_.notifier->notify(
        fmt::format("STATUS=waiting for {} client(s) to watch", config_.wait_clients));
  } else {
    start_sources();
  }
  while (!done_)
    loop_.run_once(-1);
  save_bias();
  publisher_->close_all();
  if (!own_socket_path_.empty()) ::unlink(own_socket_path_.c_str());
  own_socket_path_.clear();
  if (several()) {
    for (const auto& ch : channels_)
      log_->info("source {}: stopped after {} samples", ch->name, ch->pipeline.samples());
  } else {
    log_->info("stopped after {} samples", channels_.front()->pipeline.samples());
  }
  return exit_status_;
}

void Daemon::start_sources() {
  if (source_started_) return;
  source_started_ = true;
  for (auto& ch : channels_) {
    if (config_.wait_clients > 0 && ch->remake) {
      try {
        // The first source goes before the second is made: a device that takes one reader (an
        // IIO node) would refuse the second, and the first's close would undo its set-up.
        ch->source.reset();
        ch->source = ch->remake();
        ch->description = ch->source->describe();
      } catch (const std::exception& e) {
        if (!several()) throw RuntimeError(fmt::format("starting the source: {}", e.what()));
        on_source_end(*ch, fmt::format("starting the source: {}", e.what()));
        continue;
      }
    }
    arm_source_timer(*ch, parts_.clock->now_ns());
  }
}

void Daemon::arm_source_timer(SourceChannel& ch, std::int64_t at_ns) {
  ch.timer.request(at_ns);
}

void Daemon::update_source_fd(SourceChannel& ch) {
  const int fd = ch.ended || draining_ || !ch.source ? -1 : ch.source->poll_fd();
  if (fd == ch.fd) return;
  if (ch.fd >= 0) loop_.remove(ch.fd);
  ch.fd = fd;
  SourceChannel* raw = &ch;
  if (fd >= 0) loop_.add(fd, EPOLLIN, [this, raw](std::uint32_t) { step_source(*raw); });
}

void Daemon::step_source(SourceChannel& ch) {
  if (!source_started_ || ch.ended || draining_ || !ch.source) return;
  const std::int64_t now = parts_.clock->now_ns();
  batch_.clear();
  std::optional<std::int64_t> next;
  try {
    next = ch.source->step(now, batch_);
  } catch (const std::exception& e) {
    if (!several()) throw RuntimeError(fmt::format("source {}: {}", ch.description, e.what()));
    // Beside other sources, a throw is one more way to fail: the others go on.
    on_source_end(ch, e.what());
    return;
  }
  auto& snapshots = ch.snapshots;
  snapshots.clear();
  if (!batch_.empty()) track_realtime(ch);
  for (const auto& s : batch_) {
    snapshots.push_back(ch.pipeline.process(s));
    ch.history.push(snapshots.back());
    log_state_changes(ch, snapshots.back());
  }
  send_or_hold(ch, now);
  // The redundant output is fed as samples come (its checks run on host time) and is not
  // coalesced.
  if (redundant_ && !snapshots.empty()) feed_redundant(ch, parts_.clock->now_ns());
  if (!batch_.empty() && ch.index == 0 && triggers_.pending() != 0) resolve_triggers();
  if (!batch_.empty()) {
    ch.last_sample_ns = now;
    // A source that delivers has recovered: its next failure is retried after the minimum.
    ch.failures_in_row = 0;
    ch.backoff.reset();
    ch.ready = true;
    if (!ready_sent_) {
      ready_sent_ = true;
      parts_.notifier->notify("READY=1\nSTATUS=streaming");
      log_->info("first sample; ready");
    }
    if (ch.was_stale) {
      ch.was_stale = false;
      log_->info("{}samples flow again", log_prefix(ch));
    }
  }
  if (!next) {
    on_source_end(ch, ch.source->failure());
    return;
  }
  update_source_fd(ch);
  arm_source_timer(ch, *next);
}

void Daemon::send_or_hold(SourceChannel& ch, std::int64_t now) {
  const auto window_ns = static_cast<std::int64_t>(config_.coalesce_us) * 1000;
  if (window_ns == 0 && ch.unsent.empty()) {
    publish_snapshots(ch, ch.snapshots);
    return;
  }
  if (ch.snapshots.empty()) return;
  if (ch.unsent.empty()) ch.unsent_since_ns = now;
  ch.unsent.insert(ch.unsent.end(), ch.snapshots.begin(), ch.snapshots.end());
  if (now - ch.unsent_since_ns >= window_ns) {
    flush_unsent(ch);
  } else {
    ch.flush_timer.request(ch.unsent_since_ns + window_ns);
  }
}

void Daemon::on_flush_timer(SourceChannel& ch) {
  ch.flush_timer.expired();
  if (ch.unsent.empty()) return;
  // The expiry may be one armed for an earlier window that the step already sent out.
  const std::int64_t due =
      ch.unsent_since_ns + static_cast<std::int64_t>(config_.coalesce_us) * 1000;
  if (parts_.clock->now_ns() >= due) {
    flush_unsent(ch);
  } else {
    ch.flush_timer.request(due);
  }
}

void Daemon::flush_unsent(SourceChannel& ch) {
  if (ch.unsent.empty()) return;
  publish_snapshots(ch, ch.unsent);
  ch.unsent.clear();
}

void Daemon::publish_snapshots(SourceChannel& ch, std::span<const Snapshot> snapshots) {
  // One write per client per batch: a backlog goes out in large sendmsg() calls.
  const std::int64_t publish_ns = parts_.clock->now_ns();
  if (ch.source && ch.source->host_time())
    for (const auto& s : snapshots)
      ch.latency.add(publish_ns - s.raw.t_ns);
  publisher_->publish(snapshots, publish_ns, ch.index);
}

void Daemon::on_source_end(SourceChannel& ch, const std::string& failure) {
  flush_unsent(ch);  // the records held for coalescing belong to the stream that ends
  ch.ended = true;
  update_source_fd(ch);
  ch.timer.disarm();
  ch.failure = failure;
  if (!several()) {
    if (!failure.empty()) {
      // Exit 1 so that a service manager's Restart=on-failure sees the failure.
      log_->error("source {} failed: {}", ch.description, failure);
      ch.given_up = true;
      exit_status_ = 1;
      begin_drain("source failed");
    } else {
      begin_drain("source ended");
    }
    return;
  }
  if (!failure.empty()) {
    if (ch.remake && ch.failures_in_row < kMaxRestarts) {
      ++ch.failures_in_row;
      ch.restart_at_ns = ch.backoff.schedule(parts_.clock->now_ns());
      log_->error("source {} ({}) failed: {}; the others go on, restart {} of {} in {:.2f} s",
                  ch.name, ch.description, failure, ch.failures_in_row, kMaxRestarts,
                  static_cast<double>(*ch.restart_at_ns - parts_.clock->now_ns()) * 1e-9);
      return;
    }
    ch.given_up = true;
    exit_status_ = 1;
    log_->error("source {} ({}) failed: {}; given up{}", ch.name, ch.description, failure,
                ch.remake ? fmt::format(" after {} restarts without a sample", kMaxRestarts) : "");
    publisher_->end_streams_of(ch.index, fmt::format("source {} failed", ch.name));
  } else {
    log_->info("source {} ({}) ended", ch.name, ch.description);
    publisher_->end_streams_of(ch.index, fmt::format("source {} ended", ch.name));
  }
  const bool all_done = std::all_of(channels_.begin(), channels_.end(),
                                    [](const auto& c) { return c->ended && !c->restart_at_ns; });
  if (all_done)
    begin_drain(exit_status_ != 0 ? "every source failed or ended" : "every source ended");
}

void Daemon::restart_due(SourceChannel& ch, std::int64_t now) {
  if (!ch.restart_at_ns || now < *ch.restart_at_ns || draining_) return;
  ch.restart_at_ns.reset();
  ++ch.restarts;
  try {
    ch.source.reset();  // a device that takes one reader is let go before it is opened again
    ch.source = ch.remake();
    ch.description = ch.source->describe();
  } catch (const std::exception& e) {
    on_source_end(ch, fmt::format("making the source again: {}", e.what()));
    return;
  }
  log_->info("source {}: restarted ({})", ch.name, ch.description);
  ch.ended = false;  // `failure` stays: status shows why it was restarted
  arm_source_timer(ch, now);
}

void Daemon::track_realtime(SourceChannel& ch) {
  // Both clocks back to back: the step's own time may be from before the source's work.
  const std::int64_t mono = parts_.clock->now_ns();
  if (const auto step = realtime_.update(mono, parts_.clock->realtime_ns()))
    log_->warn("the wall clock stepped by {:+.3f} s; UTC stamps follow it from now on",
               static_cast<double>(*step) * 1e-9);
  ch.pipeline.set_realtime_offset(ch.source->host_time() ? realtime_.offset_ns() : std::nullopt);
}

void Daemon::log_state_changes(SourceChannel& ch, const Snapshot& snap) {
  using namespace quatd::client;
  constexpr std::uint16_t kState = kFlagAttitudeValid | kFlagHeadingValid | kFlagMagDisturbed |
                                   kFlagMode6d | kFlagHeadingInitializing;
  const std::uint16_t now = snap.flags & kState;
  if (now == ch.state_flags) return;
  const std::uint16_t was = ch.state_flags;
  ch.state_flags = now;
  if (!log_->should_log(spdlog::level::debug)) return;
  std::vector<std::string> parts;
  for (std::size_t i = 0; i < 16; ++i) {
    const auto bit = static_cast<std::uint16_t>(1u << i);
    if (!((now ^ was) & bit)) continue;
    const auto names = flag_names(bit);
    if (!names.empty()) parts.push_back(fmt::format("{}{}", now & bit ? "+" : "-", names[0]));
  }
  log_->debug("{}sample {} (t {:.3f} s): state {}", log_prefix(ch), snap.seq,
              static_cast<double>(snap.raw.t_ns) * 1e-9, fmt::join(parts, " "));
}

void Daemon::feed_redundant(const SourceChannel& ch, std::int64_t publish_ns) {
  auto& r = *redundant_;
  const auto member = r.member_of_channel[ch.index];
  if (!member) return;
  r.batch.clear();
  for (const auto& s : ch.snapshots) {
    if (auto out = r.logic.feed(*member, s, publish_ns)) {
      r.history.push(*out);
      r.batch.push_back(std::move(*out));
    }
  }
  if (!r.batch.empty()) {
    r.current = r.batch.back();
    r.last_ns = publish_ns;
    publisher_->publish(r.batch, publish_ns, channels_.size());
  }
  publish_redundancy_events();
}

void Daemon::publish_redundancy_events() {
  for (const auto& e : redundant_->logic.take_events()) {
    const std::string_view kind = to_string(e.kind);
    const std::string& name = redundant_->logic.settings().name;
    nlohmann::json line = {{"class", "REDUNDANCY"},
                           {"source", name},
                           {"event", kind},
                           {"member", e.member},
                           {"reason", e.reason}};
    if (e.kind == RedundancyEvent::Kind::kFailover) line["from"] = e.from;
    if (e.kind == RedundancyEvent::Kind::kDisagreement) line["with"] = e.from;
    if (e.kind == RedundancyEvent::Kind::kReadmitted) {
      log_->info("redundant {}: {} back in ({})", name, e.member, e.reason);
    } else if (e.kind == RedundancyEvent::Kind::kFailover) {
      log_->warn("redundant {}: failover from {} to {}", name, e.from, e.member);
    } else if (e.kind == RedundancyEvent::Kind::kExcluded) {
      log_->warn("redundant {}: {} left out: {}", name, e.member, e.reason);
    } else {
      log_->warn("redundant {}: {} and {} disagree: {}", name, e.member, e.from, e.reason);
    }
    publisher_->publish_line(channels_.size(), line.dump() + "\n");
  }
}

bool Daemon::stale(std::size_t source) const {
  if (is_redundant(source)) {
    if (redundant_->last_ns == 0) return true;
    const auto quiet = parts_.clock->now_ns() - redundant_->last_ns;
    return static_cast<double>(quiet) * 1e-9 > config_.stale_after_s;
  }
  const auto& ch = *channels_[source];
  if (ch.last_sample_ns == 0) return true;
  const auto quiet = parts_.clock->now_ns() - ch.last_sample_ns;
  return static_cast<double>(quiet) * 1e-9 > config_.stale_after_s;
}

std::string Daemon::log_prefix(const SourceChannel& ch) const {
  // With several sources every line about one says which; with one, lines stay as they were.
  return several() ? fmt::format("source {}: ", ch.name) : std::string();
}

bool Daemon::any_flowing() const {
  for (std::size_t i = 0; i < channels_.size(); ++i)
    if (!stale(i)) return true;
  return false;
}

tl::expected<std::size_t, std::string> Daemon::find_source(std::string_view name) const {
  std::vector<std::string_view> known;
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    if (channels_[i]->name == name) return i;
    known.push_back(channels_[i]->name);
  }
  if (redundant_) {
    if (redundant_->logic.settings().name == name) return channels_.size();
    known.push_back(redundant_->logic.settings().name);
  }
  return tl::unexpected(
      fmt::format("watch: unknown source '{}' (known: {})", name, fmt::join(known, ", ")));
}

void Daemon::on_trigger_line(std::size_t i) {
  auto& t = parts_.triggers[i];
  edges_.clear();
  const auto n = t.line->read_edges(edges_);
  if (!n) {
    // A line that cannot be read stays readable: it would spin the loop. It is dropped.
    trigger_failed_[i] = true;
    log_->error("trigger {} ({}): cannot read its edges ({}); no more TRIGGER records from it",
                t.name, t.line->describe(), n.error().message());
    loop_.remove(t.line->fd());
    return;
  }
  const std::int64_t now = parts_.clock->now_ns();
  for (const std::int64_t e : edges_)
    triggers_.add(i, e, now);
  resolve_triggers();
}

void Daemon::resolve_triggers() {
  triggers_.resolve(channels_.front()->history, parts_.clock->now_ns(),
                    [this](const TriggerEvent& e) {
                      const std::string& name = parts_.triggers[e.line].name;
                      if (!e.at) log_->debug("trigger {} #{}: {}", name, e.seq, e.at.error());
                      publisher_->publish_trigger(name, e.seq, e.t_ns, e.at);
                    });
}

nlohmann::json Daemon::triggers_status() const {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t i = 0; i < parts_.triggers.size(); ++i)
    j[parts_.triggers[i].name] = {{"line", parts_.triggers[i].line->describe()},
                                  {"edges", triggers_.count(i)},
                                  {"failed", static_cast<bool>(trigger_failed_[i])}};
  return j;
}

void Daemon::housekeeping() {
  const std::int64_t now = parts_.clock->now_ns();
  publisher_->tick();
  if (redundant_ && source_started_) {
    // A member that went silent is noticed even when no other delivers.
    redundant_->logic.tick(now);
    publish_redundancy_events();
  }
  // Edges whose sample never came (the source stopped) are answered after their wait.
  if (triggers_.pending() != 0) resolve_triggers();
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    auto& ch = *channels_[i];
    restart_due(ch, now);
    ch.rate_window.emplace_back(now, ch.pipeline.samples());
    while (ch.rate_window.size() > 2 && now - ch.rate_window[1].first >= kRateWindowNs)
      ch.rate_window.pop_front();
    if (source_started_ && !ch.ended && ch.ready && !ch.was_stale && stale(i)) {
      ch.was_stale = true;
      log_->warn("{}no sample for more than {} s: records are stale{}", log_prefix(ch),
                 config_.stale_after_s, several() ? "" : ", watchdog pings stop");
    }
  }

  // With several sources, one that flows keeps the daemon alive: the others are restarted here.
  const bool quiet = !any_flowing();
  if (const auto period = parts_.notifier->watchdog_period_ns()) {
    // Only a flowing source keeps the service manager's watchdog fed.
    if (!quiet && now - last_watchdog_ns_ >= *period / 2) {
      parts_.notifier->notify("WATCHDOG=1");
      last_watchdog_ns_ = now;
    }
  }
  if (now - last_status_ns_ >= kStatusPeriodNs) {
    last_status_ns_ = now;
    const char* what = !source_started_ ? "waiting for clients"
                       : draining_      ? "draining"
                       : !ready_sent_   ? "starting"
                       : quiet          ? "stale"
                                        : "streaming";
    parts_.notifier->notify(fmt::format("STATUS={} {:.1f} Hz, {} clients", what,
                                        channels_.front()->input_rate_hz(), publisher_->clients()));
  }
  if (draining_ && (publisher_->flushed() || now >= drain_deadline_ns_)) {
    if (!publisher_->flushed()) log_->warn("drain timeout: some client queues not flushed");
    done_ = true;
  }
}

void Daemon::begin_drain(std::string_view why) {
  if (draining_) return;
  draining_ = true;
  log_->info("{}: draining clients (at most {} s)", why, config_.drain_timeout_s);
  parts_.notifier->notify("STOPPING=1");
  for (auto& ch : channels_) {
    flush_unsent(*ch);
    update_source_fd(*ch);
    ch->timer.disarm();
  }
  publisher_->stop_listening();
  publisher_->end_streams(why);
  drain_deadline_ns_ =
      parts_.clock->now_ns() + static_cast<std::int64_t>(config_.drain_timeout_s * 1e9);
  if (publisher_->flushed()) done_ = true;
}

void Daemon::on_signal() {
  signalfd_siginfo si{};
  while (::read(signal_fd_.get(), &si, sizeof(si)) == static_cast<ssize_t>(sizeof(si))) {
    if (si.ssi_signo == SIGHUP) {
      reload();
    } else {
      begin_drain(si.ssi_signo == SIGINT ? "SIGINT" : "SIGTERM");
    }
  }
}

void Daemon::reload() {
  if (!parts_.reload) {
    log_->info("SIGHUP: no configuration file to reload");
    return;
  }
  Config fresh;
  try {
    fresh = parts_.reload();
  } catch (const std::exception& e) {
    log_->error("SIGHUP: keeping the running configuration: {}", e.what());
    return;
  }
  bool sources_changed = fresh.sources.size() != config_.sources.size();
  for (std::size_t i = 0; !sources_changed && i < fresh.sources.size(); ++i)
    sources_changed = fresh.sources[i].name != config_.sources[i].name ||
                      fresh.sources[i].uri != config_.sources[i].uri ||
                      fresh.sources[i].state_file != config_.sources[i].state_file;
  if (sources_changed || fresh.socket_path != config_.socket_path ||
      fresh.listen != config_.listen || fresh.state_file != config_.state_file)
    log_->warn("SIGHUP: source and socket changes take effect at the next start");
  // Each running source takes the calibration of the source of its name in the new file.
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    auto& ch = *channels_[i];
    const Calibration* cal =
        channels_.size() == 1 && fresh.sources.size() <= 1 ? &calibration_of(fresh, 0) : nullptr;
    for (const auto& src : fresh.sources)
      if (src.name == ch.name) cal = &src.calibration;
    if (cal) ch.pipeline.reconfigure(*cal, fresh.filter);
    ch.pipeline.set_declination_deg(fresh.declination_deg);
  }
  PublisherSettings settings = publisher_settings(fresh, parts_.release);
  settings.source_labels =
      source_labels(channels_, redundant_ ? &redundant_->logic.settings().name : nullptr);
  publisher_->set_settings(settings);
  log_->set_level(spdlog::level::from_str(fresh.log_level));
  // What only a restart changes stays as it runs (status and the bias files refer to it); the
  // calibrations of the sources kept are the fresh ones.
  std::vector<SourceSpec> running = config_.sources;
  for (auto& r : running)
    for (const auto& f : fresh.sources)
      if (f.name == r.name) {
        r.calibration = f.calibration;
        r.calibration_quality = f.calibration_quality;
        r.calibration_file = f.calibration_file;
        r.mounting = f.mounting;
      }
  fresh.sources = std::move(running);
  fresh.state_file = config_.state_file;
  fresh.socket_path = config_.socket_path;
  fresh.listen = config_.listen;
  config_ = fresh;
  log_->info("SIGHUP: filter, calibration and output settings reloaded");
}

void Daemon::save_bias() {
  for (std::size_t i = 0; i < channels_.size(); ++i)
    save_bias(*channels_[i], i);
}

void Daemon::save_bias(SourceChannel& ch, std::size_t i) {
  const auto state = state_file(ch, i);
  if (!state) return;
  const auto& [file, who] = *state;
  // relearn starts from zero: a run that never rested long enough to learn a bias must not
  // overwrite the one a previous run learnt. Three time constants at rest: within 5 % of it.
  const double settled_s = 3.0 * config_.filter.tau_bias_rest_s;
  if (config_.bias_policy == BiasPolicy::kRelearn && ch.pipeline.rest_seconds() < settled_s) {
    log_->info(
        "{}gyro bias not saved: {:.1f} s at rest this run, {:.1f} s needed to trust it ({} "
        "kept)",
        who, ch.pipeline.rest_seconds(), settled_s, file);
    return;
  }
  try {
    const auto mag = mag_calibration_to_save(ch);
    save_state(file, ch.pipeline.gyro_bias(), mag);
    log_->info("{}gyro bias{} saved to {}", who, mag ? " and online calibration" : "", file);
  } catch (const std::exception& e) {
    log_->error("{}saving the gyro bias: {}", who, e.what());
    exit_status_ = 1;  // the learnt bias is lost: not a clean stop
  }
}

void Daemon::on_watch() {
  ++watch_commands_;
  if (!source_started_ && watch_commands_ >= config_.wait_clients) {
    log_->info("{} client(s) watching: starting the source", watch_commands_);
    start_sources();
  }
}

std::optional<std::string> Daemon::control(const Command& command, std::size_t source) {
  if (is_redundant(source)) {
    // On the output, a command acts on every member, so that they stay comparable.
    std::optional<std::string> first_error;
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      if (!redundant_->member_of_channel[i]) continue;
      auto err = control(command, i);
      if (err && !first_error) first_error = std::move(err);
    }
    if (std::holds_alternative<ResetCommand>(command)) {
      redundant_->logic.reset();
      redundant_->history.clear();
      redundant_->current.reset();
    }
    return first_error;
  }
  auto& ch = *channels_[source];
  auto& pipeline = ch.pipeline;
  if (std::holds_alternative<ResetCommand>(command)) {
    pipeline.reset();
    // The estimate starts again: no instant before the reset is to be blended with one after.
    ch.history.clear();
  } else if (const auto* h = std::get_if<SetHeadingCommand>(&command)) {
    if (!pipeline.last()) return "set_heading: no sample yet";
    pipeline.set_heading_deg(h->deg, h->frame.value_or(config_.default_frame));
  } else if (std::holds_alternative<TareCommand>(command)) {
    if (!pipeline.last()) return "tare: no sample yet";
    pipeline.tare();
  } else if (const auto* a = std::get_if<AidCommand>(&command)) {
    pipeline.set_speed(a->speed_m_s);
  }
  return std::nullopt;
}

namespace {

nlohmann::json calibration_json(const Calibration& cal, const std::string& file,
                                const std::string& quality) {
  nlohmann::json j = {{"identity", cal.is_identity()},
                      {"file", file.empty() ? nlohmann::json(nullptr) : nlohmann::json(file)}};
  // The quality table was parsed when the file was read; a parse failure here cannot happen
  // but must not take STATUS down with it.
  j["quality"] =
      quality.empty() ? nlohmann::json(nullptr) : nlohmann::json::parse(quality, nullptr, false);
  return j;
}

nlohmann::json counters_json(const drivers::Source* src, std::uint64_t* bad_frames) {
  nlohmann::json counters = nlohmann::json::object();
  if (!src) return counters;
  for (const auto& c : src->counters()) {
    counters[std::string(c.name)] = c.value;
    if (bad_frames && c.name == "bad_frames") *bad_frames = c.value;
  }
  return counters;
}

// STATUS "online_calibration": what the filter has learned of the magnetometer (null when off).
nlohmann::json online_calibration_json(const fusion::Filter& f) {
  using nlohmann::json;
  if (!f.params().mag_calibration || !f.params().use_mag) return nullptr;
  const fusion::MagCalibrator& m = f.state().mag_cal;
  const fusion::Vec3 b = m.hard_iron();
  const fusion::Mat3& t = m.correction;
  return {{"applied", m.applied},
          {"pairs", m.pairs},
          {"hard_iron_uT", {b.x, b.y, b.z}},
          {"hard_iron_sd_uT", m.offset_var > 0.0 ? json(std::sqrt(m.offset_var)) : json(nullptr)},
          {"soft_iron",
           {{t(0, 0), t(0, 1), t(0, 2)}, {t(1, 0), t(1, 1), t(1, 2)}, {t(2, 0), t(2, 1), t(2, 2)}}},
          {"lag_ms", m.lag_s * 1e3}};
}

}  // namespace

nlohmann::json Daemon::calibration_status() const {
  const std::string quality = config_.sources.empty() ? config_.calibration_quality
                                                      : config_.sources[0].calibration_quality;
  return calibration_json(calibration_of(config_, 0), calibration_file_of(config_, 0), quality);
}

const char* Daemon::state_name(const SourceChannel& ch, bool quiet) const {
  if (!source_started_) return "waiting_for_clients";
  if (draining_) return "draining";
  if (ch.given_up) return "failed";
  if (ch.restart_at_ns) return "restarting";
  if (ch.ended) return "ended";
  if (!ch.ready) return "starting";
  return quiet ? "stale" : "streaming";
}

nlohmann::json Daemon::sources_status() const {
  using nlohmann::json;
  json list = json::array();
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const auto& ch = *channels_[i];
    const bool quiet = stale(i);
    const auto b = ch.pipeline.gyro_bias();
    std::uint16_t flags =
        ch.pipeline.last() ? ch.pipeline.last()->flags : std::uint16_t{client::kFlagInitializing};
    if (quiet) flags |= client::kFlagStale;
    const std::string quality = i < config_.sources.size() ? config_.sources[i].calibration_quality
                                                           : config_.calibration_quality;
    list.push_back({
        {"name", ch.name},
        {"uri", i < config_.sources.size() ? json(config_.sources[i].uri) : json(nullptr)},
        {"description", ch.description},
        {"state", state_name(ch, quiet)},
        {"driver_state", ch.source ? json(drivers::to_string(ch.source->state())) : json(nullptr)},
        {"counters", counters_json(ch.source.get(), nullptr)},
        {"rate_hz", ch.input_rate_hz()},
        {"samples", ch.pipeline.samples()},
        {"stale", quiet},
        {"gyro_bias", {b.x, b.y, b.z}},
        {"restarts", ch.restarts},
        {"failure", ch.failure.empty() ? json(nullptr) : json(ch.failure)},
        {"calibration",
         calibration_json(calibration_of(config_, i), calibration_file_of(config_, i), quality)},
        {"online_calibration", online_calibration_json(ch.pipeline.filter())},
        {"flags", json::parse(flags_json(flags))},
    });
  }
  return list;
}

nlohmann::json Daemon::status() const {
  using nlohmann::json;
  // The top-level fields describe the first source, as they did when there was only one.
  const auto& ch = *channels_.front();
  std::uint64_t bad_frames = 0;
  const json counters = counters_json(ch.source.get(), &bad_frames);
  const auto& pipeline = ch.pipeline;
  const auto& d = pipeline.filter().diagnostics();
  const auto b = pipeline.gyro_bias();
  const std::int64_t now = parts_.clock->now_ns();
  const bool quiet = stale(0);
  std::uint16_t flags =
      pipeline.last() ? pipeline.last()->flags : std::uint16_t{client::kFlagInitializing};
  if (quiet) flags |= client::kFlagStale;
  const char* state = !source_started_ ? "waiting_for_clients"
                      : draining_      ? "draining"
                      : !ready_sent_   ? "starting"
                      : quiet          ? "stale"
                                       : "streaming";
  return json{
      {"class", "STATUS"},
      {"release", parts_.release},
      {"proto", kProtocolVersion},
      {"uptime_s", static_cast<double>(now - started_ns_) * 1e-9},
      {"state", state},
      {"source",
       {{"uri", config_.sources.empty() ? json(nullptr) : json(config_.sources[0].uri)},
        {"description", ch.description},
        {"state", ch.source ? drivers::to_string(ch.source->state()) : "ended"},
        {"counters", counters}}},
      {"sources", sources_status()},
      {"redundant", redundant_ ? redundant_->logic.status() : json(nullptr)},
      {"rate_hz", ch.input_rate_hz()},
      {"samples", pipeline.samples()},
      {"bad_frames", bad_frames},
      {"stale", quiet},
      {"gyro_bias", {b.x, b.y, b.z}},
      {"calibration", calibration_status()},
      {"online_calibration", online_calibration_json(pipeline.filter())},
      {"filter",
       {{"initializing", d.initialising},
        {"rest", d.rest},
        {"accel_rejected", d.accel_rejected},
        {"mag_rejected", d.mag_rejected},
        {"mag_used", d.mag_used},
        {"samples", d.samples},
        {"rejected_samples", d.rejected_samples},
        {"saturated_samples", d.saturated_samples},
        {"reinitialisations", d.reinitialisations},
        {"speed_aided", d.speed_aided},
        {"aid_speed", pipeline.aid_speed() ? json(*pipeline.aid_speed()) : json(nullptr)}}},
      {"events", events_status()},
      {"validity", validity_status()},
      {"time", time_status()},
      {"latency", latency_status()},
      {"triggers", triggers_status()},
      {"flags", json::parse(flags_json(flags))},
      {"heading", heading_status()},
  };
}

nlohmann::json Daemon::heading_status() const {
  const auto& pipeline = channels_.front()->pipeline;
  const auto& f = pipeline.filter();
  const bool magnetic = f.params().use_mag && f.state().heading_initialised;
  return {{"reference", !magnetic                        ? "free (6D: no magnetometer in use)"
                        : config_.declination_deg != 0.0 ? "true north"
                                                         : "magnetic north"},
          {"declination_deg", config_.declination_deg},
          {"offset_deg", pipeline.heading_offset_rad() * 180.0 / std::numbers::pi},
          {"tared", pipeline.tared()}};
}

nlohmann::json Daemon::events_status() const {
  const auto& pipeline = channels_.front()->pipeline;
  const auto& e = pipeline.events();
  const auto& d = pipeline.filter().diagnostics();
  return {{"saturated_samples", e.saturated},
          {"after_gap_samples", e.after_gap},
          {"time_estimated_samples", e.time_estimated},
          {"rejected_samples", d.rejected_samples}};
}

nlohmann::json Daemon::validity_status() const {
  using namespace quatd::client;
  const auto& v = channels_.front()->pipeline.validity();
  const auto& c = v.changes();
  const std::uint16_t f = stale(0) ? 0 : v.flags();
  return {{"attitude_valid", (f & kFlagAttitudeValid) != 0},
          {"heading_valid", (f & kFlagHeadingValid) != 0},
          {"changes",
           {{"attitude_valid", c.attitude_valid},
            {"heading_valid", c.heading_valid},
            {"mag_disturbed", c.mag_disturbed},
            {"mode_6d", c.mode_6d},
            {"heading_initializing", c.heading_initializing}}}};
}

nlohmann::json Daemon::time_status() const {
  const auto offset = realtime_.offset_ns();
  const auto& src = channels_.front()->source;
  const bool host = !src || src->host_time();
  return {{"clock", host ? "monotonic" : "source"},
          {"realtime_offset_s",
           offset ? nlohmann::json(static_cast<double>(*offset) * 1e-9) : nlohmann::json(nullptr)},
          {"clock_steps", realtime_.steps()}};
}

nlohmann::json Daemon::latency_status() const {
  const auto& ch = *channels_.front();
  if (ch.source && !ch.source->host_time()) return nullptr;
  const auto s = ch.latency.summary();
  constexpr double kUs = 1e-3;
  return {{"samples", s.samples},
          {"p50_us", static_cast<double>(s.p50_ns) * kUs},
          {"p99_us", static_cast<double>(s.p99_ns) * kUs},
          {"max_us", static_cast<double>(s.max_ns) * kUs}};
}

}  // namespace quatd::daemon
