// SPDX-License-Identifier: MIT
#include "quatd/daemon/event_loop.hpp"

#include <sys/epoll.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>
#include <vector>

namespace quatd::daemon {

Fd& Fd::operator=(Fd&& o) noexcept {
  if (this != &o) {
    reset();
    fd_ = o.release();
  }
  return *this;
}
Fd::~Fd() {
  reset();
}
void Fd::reset() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

EventLoop::EventLoop() : epfd_(::epoll_create1(EPOLL_CLOEXEC)) {
  if (epfd_ < 0) throw std::system_error(errno, std::generic_category(), "epoll_create1");
}

EventLoop::~EventLoop() {
  ::close(epfd_);
}

void EventLoop::add(int fd, std::uint32_t events, Handler handler) {
  const std::uint64_t id = next_id_++;
  epoll_event ev{};
  ev.events = events;
  ev.data.u64 = id;
  if (::epoll_ctl(epfd_, EPOLL_CTL_ADD, fd, &ev) != 0)
    throw std::system_error(errno, std::generic_category(), "epoll_ctl add");
  entries_.emplace(id, Entry{fd, std::move(handler)});
  by_fd_[fd] = id;
}

void EventLoop::modify(int fd, std::uint32_t events) {
  const auto it = by_fd_.find(fd);
  if (it == by_fd_.end()) return;
  epoll_event ev{};
  ev.events = events;
  ev.data.u64 = it->second;
  if (::epoll_ctl(epfd_, EPOLL_CTL_MOD, fd, &ev) != 0)
    throw std::system_error(errno, std::generic_category(), "epoll_ctl mod");
}

void EventLoop::remove(int fd) noexcept {
  const auto it = by_fd_.find(fd);
  if (it == by_fd_.end()) return;
  ::epoll_ctl(epfd_, EPOLL_CTL_DEL, fd, nullptr);
  entries_.erase(it->second);
  by_fd_.erase(it);
}

void EventLoop::defer(std::function<void()> task) {
  deferred_.push_back(std::move(task));
}

int EventLoop::run_once(int timeout_ms) {
  ++turn_;
  epoll_event events[64];
  // Tasks deferred during this turn wait for the next one, so a task that defers itself
  // again cannot starve the descriptors.
  std::vector<std::function<void()>> tasks;
  tasks.swap(deferred_);
  const int n = ::epoll_wait(epfd_, events, 64, tasks.empty() ? timeout_ms : 0);
  if (n < 0 && errno != EINTR) {
    deferred_.insert(deferred_.begin(), std::make_move_iterator(tasks.begin()),
                     std::make_move_iterator(tasks.end()));
    throw std::system_error(errno, std::generic_category(), "epoll_wait");
  }
  for (int i = 0; i < n; ++i) {
    // A copy first: epoll_event is packed on x86-64, so data.u64 can be misaligned, and
    // find() would bind a reference to it.
    const std::uint64_t id = events[i].data.u64;
    const auto it = entries_.find(id);
    if (it == entries_.end()) continue;  // removed by an earlier handler of this batch
    // Copy: the handler may remove its own entry.
    Handler h = it->second.handler;
    h(events[i].events);
  }
  for (auto& task : tasks)
    task();
  return n < 0 ? 0 : n;
}

}  // namespace quatd::daemon
