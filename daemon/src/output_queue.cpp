// SPDX-License-Identifier: MIT
// Writes gather up to kIov records into one sendmsg() so that a client that has fallen behind
// catches up in few system calls; MSG_NOSIGNAL keeps a vanished peer from raising SIGPIPE. A
// record with a descriptor attached starts a sendmsg() of its own, so that the descriptor
// arrives with that record's first byte and not with whatever came before it.
#include "quatd/daemon/output_queue.hpp"

#include <sys/socket.h>
#include <sys/uio.h>

#include <cerrno>
#include <cstring>

namespace quatd::daemon {
namespace {
constexpr std::size_t kIov = 64;

// sendmsg() of `iov`, with `attached` (when valid) as SCM_RIGHTS.
ssize_t send_iov(int fd, iovec* iov, std::size_t n, const Fd& attached) noexcept {
  msghdr msg{};
  msg.msg_iov = iov;
  msg.msg_iovlen = n;
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))] = {};
  if (attached.valid()) {
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    cmsghdr* c = CMSG_FIRSTHDR(&msg);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SCM_RIGHTS;
    c->cmsg_len = CMSG_LEN(sizeof(int));
    const int passed = attached.get();
    std::memcpy(CMSG_DATA(c), &passed, sizeof(int));
  }
  return ::sendmsg(fd, &msg, MSG_NOSIGNAL | MSG_DONTWAIT);
}

}  // namespace

bool OutputQueue::over_limit() const noexcept {
  return (limits_.max_bytes != 0 && bytes_ > limits_.max_bytes) ||
         (limits_.max_records != 0 && items_.size() > limits_.max_records);
}

bool OutputQueue::push(SharedRecord record, bool droppable, Fd attached) {
  bytes_ += record->size();
  if (!droppable || attached.valid()) {
    reply_bytes_ += record->size();
    items_.push_back({std::move(record), false, std::move(attached)});
    return reply_bytes_ <= kMaxReplyBytes;
  }
  items_.push_back({std::move(record), true, Fd()});
  if (!over_limit()) return true;
  // Oldest first; the front is kept if partly sent (the stream must stay framed), and the
  // newest is always kept.
  std::size_t i = front_sent_ > 0 ? 1 : 0;
  while (over_limit() && i + 1 < items_.size()) {
    if (!items_[i].droppable) {
      ++i;
      continue;
    }
    bytes_ -= items_[i].data->size();
    items_.erase(items_.begin() + static_cast<std::ptrdiff_t>(i));
    ++dropped_;
  }
  return true;
}

bool OutputQueue::send(int fd, SharedRecord record, bool droppable, Fd attached) {
  if (!items_.empty()) {
    // Order is kept: behind what is waiting. An over-full reply queue is the caller's to close.
    if (!push(std::move(record), droppable, std::move(attached))) return false;
    return write_to(fd);
  }
  if (attached.valid()) {
    // The rare reply with a descriptor: through the queue, whose sendmsg() attaches it.
    push(std::move(record), droppable, std::move(attached));
    return write_to(fd);
  }
  std::size_t sent = 0;
  for (;;) {
    const ssize_t n = ::send(fd, record->data(), record->size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n >= 0) {
      sent = static_cast<std::size_t>(n);
      break;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return false;
    break;
  }
  if (sent == record->size()) return true;
  push(std::move(record), droppable);  // the only item: nothing to drop
  front_sent_ = sent;
  bytes_ -= sent;
  return true;
}

bool OutputQueue::write_to(int fd) {
  while (!items_.empty()) {
    iovec iov[kIov];
    std::size_t n = 0;
    for (auto it = items_.begin(); it != items_.end() && n < kIov; ++it, ++n) {
      if (n > 0 && it->attached.valid()) break;  // its descriptor goes with its own first byte
      const std::size_t skip = n == 0 ? front_sent_ : 0;
      // sendmsg never writes through iov_base; the const_cast only meets its signature.
      iov[n].iov_base = const_cast<char*>(it->data->data()) + skip;
      iov[n].iov_len = it->data->size() - skip;
    }
    const ssize_t sent = send_iov(fd, iov, n, items_.front().attached);
    if (sent < 0) {
      if (errno == EINTR) continue;
      return errno == EAGAIN || errno == EWOULDBLOCK;
    }
    // Passed with the first byte: the peer has its own copy now.
    if (sent > 0) items_.front().attached.reset();
    auto left = static_cast<std::size_t>(sent);
    bytes_ -= left;
    while (left > 0) {
      const std::size_t rest = items_.front().data->size() - front_sent_;
      if (left >= rest) {
        left -= rest;
        if (!items_.front().droppable) reply_bytes_ -= items_.front().data->size();
        items_.pop_front();
        front_sent_ = 0;
      } else {
        front_sent_ += left;
        left = 0;
      }
    }
  }
  return true;
}

}  // namespace quatd::daemon
