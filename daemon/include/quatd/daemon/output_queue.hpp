// SPDX-License-Identifier: MIT
// OutputQueue: a client's bounded queue of encoded records. When a push goes over a limit,
// the OLDEST stream records are dropped (never the newest, never a record already partly
// sent, never a reply to a command) and counted. Stream records are shared, immutable buffers:
// one encoding of a sample is queued for every client that wants it without a copy each. A reply
// may carry a file descriptor (SCM_RIGHTS), which travels with its first byte.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

#include "quatd/daemon/event_loop.hpp"

namespace quatd::daemon {

struct QueueLimits {
  std::size_t max_bytes = 1u << 20;  ///< bytes queued, default 1 MiB; 0: no byte limit
  std::size_t max_records = 4096;    ///< records queued, default 4096; 0: no record limit
};

/// One encoded record, shared by every queue it is waiting in.
using SharedRecord = std::shared_ptr<const std::string>;

class OutputQueue {
 public:
  explicit OutputQueue(QueueLimits limits = {}) : limits_(limits) {}

  /// Queues `record`. A stream record (`droppable`) over the limits makes room by dropping
  /// the oldest stream records. Replies to commands are never dropped and never make room;
  /// returns false when more than kMaxReplyBytes of replies are waiting (a client that sends
  /// commands without reading the answers), and the caller closes that client. A valid
  /// `attached` descriptor is passed to the peer with the record's first byte (then closed
  /// here); only replies carry one.
  bool push(SharedRecord record, bool droppable, Fd attached = Fd());
  bool push(std::string record, bool droppable) {
    return push(std::make_shared<const std::string>(std::move(record)), droppable);
  }
  static constexpr std::size_t kMaxReplyBytes = 1u << 20;

  [[nodiscard]] bool empty() const noexcept { return items_.empty(); }
  [[nodiscard]] std::size_t bytes() const noexcept { return bytes_; }
  [[nodiscard]] std::size_t records() const noexcept { return items_.size(); }
  /// Stream records dropped since construction.
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }

  /// Sends as much as the socket takes now (non-blocking). Returns false when the peer is
  /// gone (EPIPE, ECONNRESET, …); true otherwise, also when the socket is full.
  bool write_to(int fd);

  /// push() then write_to(), except that a record meeting an empty queue goes straight to the
  /// socket and is queued only for what the socket did not take: the common case of a client
  /// that keeps up costs one send() and no queue operation. Same result as write_to().
  bool send(int fd, SharedRecord record, bool droppable, Fd attached = Fd());

  void set_limits(QueueLimits limits) noexcept { limits_ = limits; }
  [[nodiscard]] const QueueLimits& limits() const noexcept { return limits_; }

 private:
  struct Item {
    SharedRecord data;
    bool droppable;
    Fd attached;  ///< sent with the first byte (SCM_RIGHTS), then closed
  };
  bool over_limit() const noexcept;

  QueueLimits limits_;
  std::deque<Item> items_;
  std::size_t front_sent_ = 0;   // bytes of items_.front() already written
  std::size_t bytes_ = 0;        // unsent bytes
  std::size_t reply_bytes_ = 0;  // of which replies (approximate once partly sent)
  std::uint64_t dropped_ = 0;
};

}  // namespace quatd::daemon
