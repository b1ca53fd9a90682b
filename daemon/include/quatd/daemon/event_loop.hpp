// SPDX-License-Identifier: MIT
// EventLoop: epoll with one handler per registered descriptor. Handlers are looked up by a
// registration id, not by fd, so a descriptor closed and reused inside one batch of events
// never receives the events of its predecessor. Deferred tasks let a handler that stopped
// early for fairness (a client's command budget) come back without waiting for new input.
#pragma once

#include <cstdint>
#include <functional>
#include <unordered_map>
#include <vector>

namespace quatd::daemon {

class EventLoop {
 public:
  using Handler = std::function<void(std::uint32_t events)>;

  EventLoop();  ///< throws std::system_error
  ~EventLoop();
  EventLoop(const EventLoop&) = delete;
  EventLoop& operator=(const EventLoop&) = delete;

  /// Watches `fd` for `events` (EPOLLIN, EPOLLOUT, …); throws std::system_error.
  void add(int fd, std::uint32_t events, Handler handler);
  void modify(int fd, std::uint32_t events);
  /// Forgets `fd` (call before closing it); unknown fds are ignored.
  void remove(int fd) noexcept;
  [[nodiscard]] bool contains(int fd) const noexcept { return by_fd_.count(fd) != 0; }

  /// Runs `task` once, after the events of the next turn (a turn with tasks does not wait).
  void defer(std::function<void()> task);
  [[nodiscard]] bool has_deferred() const noexcept { return !deferred_.empty(); }
  /// Counts run_once() calls: handlers tell one turn from the next by it.
  [[nodiscard]] std::uint64_t turn() const noexcept { return turn_; }

  /// Waits at most `timeout_ms` (-1: forever; 0 when tasks are deferred), runs the handlers of
  /// ready descriptors, then the tasks deferred before this turn. Returns the number of events
  /// handled; EINTR counts as 0.
  int run_once(int timeout_ms);

 private:
  struct Entry {
    int fd;
    Handler handler;
  };
  int epfd_ = -1;
  std::uint64_t next_id_ = 1;
  std::uint64_t turn_ = 0;
  std::unordered_map<std::uint64_t, Entry> entries_;
  std::unordered_map<int, std::uint64_t> by_fd_;
  std::vector<std::function<void()>> deferred_;
};

/// An owned file descriptor, closed on destruction.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) noexcept : fd_(fd) {}
  Fd(Fd&& o) noexcept : fd_(o.release()) {}
  Fd& operator=(Fd&& o) noexcept;
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd();
  [[nodiscard]] int get() const noexcept { return fd_; }
  [[nodiscard]] bool valid() const noexcept { return fd_ >= 0; }
  int release() noexcept {
    const int f = fd_;
    fd_ = -1;
    return f;
  }
  void reset() noexcept;

 private:
  int fd_ = -1;
};

}  // namespace quatd::daemon
