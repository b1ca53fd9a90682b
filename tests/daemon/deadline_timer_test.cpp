// SPDX-License-Identifier: MIT
// DeadlineTimer: a later deadline does not re-arm the timer (no timerfd_settime per sample),
// an earlier one does, an expiry disarms so that the next deadline is armed exactly, and the
// timer never expires before the deadline it was armed for. Waits are bounded; no pass/fail
// depends on a duration.
#include "quatd/daemon/deadline_timer.hpp"

#include <poll.h>
#include <time.h>

#include <gtest/gtest.h>

namespace quatd::daemon {
namespace {

std::int64_t deadline_test_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

bool deadline_test_wait_readable(int fd) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, 5000) == 1 && (p.revents & POLLIN);
}

TEST(DeadlineTimer, ALaterDeadlineKeepsTheArmedOneAndAnEarlierOneReplacesIt) {
  DeadlineTimer t;
  const std::int64_t now = deadline_test_now_ns();
  constexpr std::int64_t kSecond = 1'000'000'000;
  t.request(now + 60 * kSecond);
  EXPECT_EQ(t.sets(), 1u);
  // A stall deadline pushed on by every sample of a fast source.
  for (int i = 1; i <= 1000; ++i)
    t.request(now + 60 * kSecond + i * 125'000);
  EXPECT_EQ(t.sets(), 1u) << "a later deadline must not re-arm the timer";
  EXPECT_EQ(t.armed_ns(), now + 60 * kSecond);
  t.request(now + 10 * kSecond);  // a reconnect backoff shorter than the stall time
  EXPECT_EQ(t.sets(), 2u);
  EXPECT_EQ(t.armed_ns(), now + 10 * kSecond);
  t.disarm();
  EXPECT_FALSE(t.armed_ns());
  t.request(now + 60 * kSecond);
  EXPECT_EQ(t.sets(), 3u) << "after a disarm any deadline arms";
}

TEST(DeadlineTimer, AnExpiryDisarmsSoEachPacedDeadlineIsArmedAndNoneComesEarly) {
  // A replay stepped only by its timer: each expiry is followed by the next sample's deadline,
  // which is later than the one that expired and must still be armed.
  DeadlineTimer t;
  std::int64_t due = deadline_test_now_ns();
  for (unsigned i = 1; i <= 5; ++i) {
    due += 2'000'000;
    t.request(due);
    EXPECT_EQ(t.sets(), i);
    ASSERT_TRUE(deadline_test_wait_readable(t.fd())) << "deadline " << i << " never expired";
    EXPECT_GE(deadline_test_now_ns(), due) << "expired before its deadline";
    t.expired();
    EXPECT_FALSE(t.armed_ns());
  }
  pollfd p{t.fd(), POLLIN, 0};
  EXPECT_EQ(::poll(&p, 1, 0), 0) << "one read consumes an expiry";
}

TEST(DeadlineTimer, ADeadlineInThePastExpiresAtOnce) {
  DeadlineTimer t;
  t.request(0);
  ASSERT_TRUE(deadline_test_wait_readable(t.fd()));
  t.expired();
  EXPECT_FALSE(t.armed_ns());
}

}  // namespace
}  // namespace quatd::daemon
