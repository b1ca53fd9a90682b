// SPDX-License-Identifier: MIT
// The publisher and its event loop driven one turn at a time in this thread, so the fairness of
// command handling can be checked turn by turn without any timing.
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <string>

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "../recording/temp_file.hpp"
#include "quatd/daemon/event_loop.hpp"
#include "quatd/daemon/listeners.hpp"
#include "quatd/daemon/publisher.hpp"

namespace quatd::daemon {
namespace {

class QuietHost final : public PublisherHost {
 public:
  [[nodiscard]] nlohmann::json status() const override { return {{"class", "STATUS"}}; }
  [[nodiscard]] const std::optional<Snapshot>& current() const override { return none_; }
  [[nodiscard]] bool stale() const override { return false; }
  std::optional<std::string> control(const Command&) override { return "not here"; }
  void on_watch() override {}

 private:
  std::optional<Snapshot> none_;
};

class PublisherTurns : public ::testing::Test {
 protected:
  PublisherTurns()
      : publisher_(loop_, host_, PublisherSettings{},
                   std::make_shared<spdlog::logger>(
                       "test", std::make_shared<spdlog::sinks::null_sink_mt>())) {
    publisher_.add_listener(listen_unix(path_, 0600, ""), Transport::kUnix);
  }

  /// A connected client whose greeting has been read.
  int connect_client() {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    path_.copy(a.sun_path, sizeof(a.sun_path) - 1);
    EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    loop_.run_once(1000);  // accept, greet
    EXPECT_EQ(lines(fd), 1u);
    fds_.push_back(fd);
    return fd;
  }

  /// Whole lines waiting on `fd` now (reads them all).
  static std::size_t lines(int fd) {
    std::size_t n = 0;
    char buf[65536];
    for (;;) {
      const ssize_t got = ::recv(fd, buf, sizeof(buf), MSG_DONTWAIT);
      if (got <= 0) return n;
      for (ssize_t i = 0; i < got; ++i)
        n += buf[i] == '\n' ? 1 : 0;
    }
  }

  static void send_all(int fd, const std::string& s) {
    ASSERT_EQ(::send(fd, s.data(), s.size(), MSG_NOSIGNAL), static_cast<ssize_t>(s.size()));
  }

  ~PublisherTurns() override {
    for (const int fd : fds_)
      ::close(fd);
  }

  testing::TempDir dir_;
  std::string path_ = (dir_.path() / "p.sock").string();
  EventLoop loop_;
  QuietHost host_;
  Publisher publisher_;
  std::vector<int> fds_;
};

TEST_F(PublisherTurns, CommandFloodIsAnsweredAFixedBudgetPerTurnWhileOthersAreServed) {
  const int flood = connect_client();
  const int other = connect_client();
  constexpr std::size_t kFlood = 100;
  std::string many;
  for (std::size_t i = 0; i < kFlood; ++i)
    many += "{\"cmd\":\"status\"}\n";
  send_all(flood, many);
  send_all(other, "{\"cmd\":\"status\"}\n");

  loop_.run_once(1000);
  EXPECT_EQ(lines(flood), Publisher::kLinesPerTurn);
  EXPECT_EQ(lines(other), 1u);  // answered in the same turn as the flood's first budget

  // The rest comes one budget per turn, without new input and without waiting.
  std::size_t answered = Publisher::kLinesPerTurn, turns = 1;
  while (answered < kFlood && turns < 100) {
    loop_.run_once(-1);
    const std::size_t got = lines(flood);
    EXPECT_LE(got, Publisher::kLinesPerTurn);
    answered += got;
    ++turns;
  }
  EXPECT_EQ(answered, kFlood);
  EXPECT_EQ(turns, (kFlood + Publisher::kLinesPerTurn - 1) / Publisher::kLinesPerTurn);
  EXPECT_FALSE(loop_.has_deferred());
  EXPECT_EQ(publisher_.clients(), 2u);
}

TEST_F(PublisherTurns, BackloggedClientThatHalfClosesGetsEveryAnswerThenIsClosed) {
  const int c = connect_client();
  std::string many;
  for (int i = 0; i < 40; ++i)
    many += "{\"cmd\":\"status\"}\n";
  send_all(c, many);
  ::shutdown(c, SHUT_WR);
  std::size_t answered = 0;
  for (int turn = 0; turn < 20 && publisher_.clients() > 0; ++turn) {
    loop_.run_once(turn == 0 ? 1000 : -1);
    answered += lines(c);
  }
  answered += lines(c);
  EXPECT_EQ(answered, 40u);
  EXPECT_EQ(publisher_.clients(), 0u);
}

TEST_F(PublisherTurns, OverlongLineBehindABacklogStillClosesTheClient) {
  const int c = connect_client();
  std::string s;
  for (std::size_t i = 0; i < Publisher::kLinesPerTurn + 2; ++i)
    s += "{\"cmd\":\"status\"}\n";
  s += std::string(kMaxLineBytes + 10, 'x') + "\n";
  send_all(c, s);
  for (int turn = 0; turn < 10 && publisher_.clients() > 0; ++turn)
    loop_.run_once(turn == 0 ? 1000 : 0);
  EXPECT_EQ(lines(c), Publisher::kLinesPerTurn + 2);  // the whole lines before it were answered
  EXPECT_EQ(publisher_.clients(), 0u);
}

TEST(EventLoopDefer, TaskRunsAfterTheNextTurnsEventsWithoutWaiting) {
  EventLoop loop;
  int runs = 0;
  loop.defer([&] { ++runs; });
  EXPECT_TRUE(loop.has_deferred());
  EXPECT_EQ(loop.run_once(-1), 0);  // would block forever without the task
  EXPECT_EQ(runs, 1);
  EXPECT_FALSE(loop.has_deferred());
}

TEST(EventLoopDefer, TaskDeferredByATaskWaitsForTheFollowingTurn) {
  EventLoop loop;
  int runs = 0;
  std::function<void()> again = [&] {
    if (++runs < 3) loop.defer(again);
  };
  loop.defer(again);
  loop.run_once(-1);
  EXPECT_EQ(runs, 1);
  loop.run_once(-1);
  EXPECT_EQ(runs, 2);
  loop.run_once(-1);
  EXPECT_EQ(runs, 3);
  EXPECT_FALSE(loop.has_deferred());
}

}  // namespace
}  // namespace quatd::daemon
