// SPDX-License-Identifier: MIT
// The per-client queue: drop-oldest under pressure, replies never dropped, framing kept.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "quatd/daemon/output_queue.hpp"

namespace quatd::daemon {
namespace {

std::string drain(int fd) {
  std::string out;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof(buf), MSG_DONTWAIT);
    if (n <= 0) return out;
    out.append(buf, static_cast<std::size_t>(n));
  }
}

TEST(OutputQueue, RecordLimitDropsTheOldestAndKeepsTheNewest) {
  OutputQueue q({0, 3});
  for (int i = 0; i < 10; ++i)
    q.push("r" + std::to_string(i) + "\n", true);
  EXPECT_EQ(q.records(), 3u);
  EXPECT_EQ(q.dropped(), 7u);
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  ASSERT_TRUE(q.write_to(sv[0]));
  EXPECT_EQ(drain(sv[1]), "r7\nr8\nr9\n");
  ::close(sv[0]);
  ::close(sv[1]);
}

TEST(OutputQueue, ByteLimitDropsTheOldest) {
  OutputQueue q({10, 0});
  q.push("aaaa", true);
  q.push("bbbb", true);
  q.push("cccc", true);  // 12 bytes > 10: "aaaa" goes
  EXPECT_EQ(q.bytes(), 8u);
  EXPECT_EQ(q.dropped(), 1u);
}

TEST(OutputQueue, RepliesAreNeverDroppedAndNeverEvictRecords) {
  OutputQueue q({0, 2});
  q.push("reply\n", false);
  q.push("s1\n", true);
  q.push("s2\n", true);
  q.push("s3\n", true);
  q.push("reply2\n", false);  // over the limit, but a reply makes no room
  EXPECT_EQ(q.dropped(), 2u);
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  ASSERT_TRUE(q.write_to(sv[0]));
  EXPECT_EQ(drain(sv[1]), "reply\ns3\nreply2\n");
  ::close(sv[0]);
  ::close(sv[1]);
}

TEST(OutputQueue, PartlySentRecordIsFinishedBeforeAnythingIsDropped) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  int small = 4096;
  ::setsockopt(sv[0], SOL_SOCKET, SO_SNDBUF, &small, sizeof(small));
  OutputQueue q({0, 2});
  const std::string big(1 << 20, 'x');
  q.push(big + "\n", true);
  ASSERT_TRUE(q.write_to(sv[0]));  // only part of it fits in the socket
  ASSERT_FALSE(q.empty());
  for (int i = 0; i < 5; ++i)
    q.push("n" + std::to_string(i) + "\n", true);
  std::string got;
  for (int i = 0; i < 10000 && !q.empty(); ++i) {
    got += drain(sv[1]);
    ASSERT_TRUE(q.write_to(sv[0]));
  }
  got += drain(sv[1]);
  EXPECT_EQ(got, big + "\nn4\n");  // the big record whole, then only the newest
  ::close(sv[0]);
  ::close(sv[1]);
}

TEST(OutputQueue, UnreadRepliesBeyondTheirLimitAreReported) {
  OutputQueue q;
  const std::string reply(1000, 'r');
  bool ok = true;
  for (int i = 0; i < 2000 && ok; ++i)
    ok = q.push(reply, false);
  EXPECT_FALSE(ok);
  EXPECT_GT(q.bytes(), OutputQueue::kMaxReplyBytes);
}

TEST(OutputQueue, PeerGoneIsReported) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  ::close(sv[1]);
  OutputQueue q;
  q.push("x\n", true);
  EXPECT_FALSE(q.write_to(sv[0]));
  ::close(sv[0]);
}

SharedRecord record(std::string s) {
  return std::make_shared<const std::string>(std::move(s));
}

TEST(OutputQueueSend, RecordMeetingAnEmptyQueueGoesStraightToTheSocket) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  OutputQueue q;
  ASSERT_TRUE(q.send(sv[0], record("a\n"), true));
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.bytes(), 0u);
  EXPECT_EQ(drain(sv[1]), "a\n");
  ::close(sv[0]);
  ::close(sv[1]);
}

TEST(OutputQueueSend, WhatTheSocketDoesNotTakeIsQueuedAndFinishedInOrder) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  int small = 4096;
  ::setsockopt(sv[0], SOL_SOCKET, SO_SNDBUF, &small, sizeof(small));
  OutputQueue q({0, 100});
  const std::string big(1 << 20, 'x');
  ASSERT_TRUE(q.send(sv[0], record(big + "\n"), true));
  ASSERT_FALSE(q.empty());  // only part of it fitted
  EXPECT_LT(q.bytes(), big.size() + 1);
  EXPECT_GT(q.bytes(), 0u);
  // Behind a waiting record, a new one is queued, not sent ahead of it.
  ASSERT_TRUE(q.send(sv[0], record("after\n"), true));
  std::string got;
  for (int i = 0; i < 10000 && !q.empty(); ++i) {
    got += drain(sv[1]);
    ASSERT_TRUE(q.write_to(sv[0]));
  }
  got += drain(sv[1]);
  EXPECT_EQ(got, big + "\nafter\n");
  EXPECT_EQ(q.bytes(), 0u);
  ::close(sv[0]);
  ::close(sv[1]);
}

TEST(OutputQueueSend, FullSocketQueuesTheWholeRecord) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK, 0, sv), 0);
  const std::string fill(4096, 'f');
  while (::send(sv[0], fill.data(), fill.size(), MSG_DONTWAIT) > 0) {
  }
  OutputQueue q;
  ASSERT_TRUE(q.send(sv[0], record("r\n"), true));
  EXPECT_EQ(q.records(), 1u);
  EXPECT_EQ(q.bytes(), 2u);
  ::close(sv[0]);
  ::close(sv[1]);
}

// What the peer receives: the bytes and the descriptors passed with them.
struct Received {
  std::string bytes;
  std::vector<int> fds;
};
Received receive_with_fds(int fd) {
  Received r;
  for (;;) {
    char buf[4096];
    alignas(cmsghdr) char control[CMSG_SPACE(4 * sizeof(int))];
    iovec iov{buf, sizeof(buf)};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd, &msg, MSG_DONTWAIT);
    if (n <= 0) return r;
    r.bytes.append(buf, static_cast<std::size_t>(n));
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
      for (std::size_t i = 0; i < (c->cmsg_len - CMSG_LEN(0)) / sizeof(int); ++i) {
        int f = -1;
        std::memcpy(&f, CMSG_DATA(c) + i * sizeof(int), sizeof(int));
        r.fds.push_back(f);
      }
    }
  }
}

TEST(OutputQueueSend, AnAttachedDescriptorReachesThePeerWithItsRecord) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  const int memfd = ::memfd_create("attached", MFD_CLOEXEC);
  ASSERT_GE(memfd, 0);
  const int passed = ::dup(memfd);
  OutputQueue q;
  // Behind a reply still queued: both go, in order, and the descriptor with the second.
  ASSERT_TRUE(q.push(record("first\n"), false));
  ASSERT_TRUE(q.send(sv[0], record("with fd\n"), false, Fd(passed)));
  EXPECT_TRUE(q.empty());
  // The queue's copy is closed once the peer has its own (looked at before receiving, which
  // may give the received descriptor the same number).
  EXPECT_EQ(::fcntl(passed, F_GETFD), -1);
  const Received r = receive_with_fds(sv[1]);
  EXPECT_EQ(r.bytes, "first\nwith fd\n");
  ASSERT_EQ(r.fds.size(), 1u);
  struct stat a {
  }, b{};
  ASSERT_EQ(::fstat(memfd, &a), 0);
  ASSERT_EQ(::fstat(r.fds[0], &b), 0);
  EXPECT_EQ(a.st_ino, b.st_ino);  // the same file
  ::close(r.fds[0]);
  ::close(memfd);
  ::close(sv[0]);
  ::close(sv[1]);
}

TEST(OutputQueueSend, PeerGoneIsReported) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  ::close(sv[1]);
  OutputQueue q;
  EXPECT_FALSE(q.send(sv[0], record("x\n"), true));
  ::close(sv[0]);
}

}  // namespace
}  // namespace quatd::daemon
