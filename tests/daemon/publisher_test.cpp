// SPDX-License-Identifier: MIT
// The publisher and its event loop driven one turn at a time in this thread, on a clock the
// test moves, so the fairness of command handling, the command rate, the caps and the line
// timeout can be checked turn by turn without any timing.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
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
  [[nodiscard]] const std::optional<Snapshot>& current(std::size_t) const override { return none_; }
  [[nodiscard]] const History& history(std::size_t) const override { return history_; }
  [[nodiscard]] bool stale(std::size_t) const override { return false; }
  [[nodiscard]] tl::expected<std::size_t, std::string> find_source(
      std::string_view name) const override {
    if (name == "imu0") return 0;
    return tl::unexpected(std::string("unknown source"));
  }
  std::optional<std::string> control(const Command&, std::size_t) override { return "not here"; }
  void on_watch() override {}
  [[nodiscard]] std::int64_t now_ns() const override { return now; }

  std::int64_t now = 1'000'000'000;

 private:
  std::optional<Snapshot> none_;
  History history_;
};

class PublisherTurns : public ::testing::Test {
 protected:
  PublisherTurns()
      : publisher_(loop_, host_, PublisherSettings{},
                   std::make_shared<spdlog::logger>(
                       "test", std::make_shared<spdlog::sinks::ostream_sink_st>(log_))) {
    publisher_.add_listener(listen_unix(path_, 0600, ""), Transport::kUnix);
  }

  /// A connected client whose greeting has been read.
  int connect_client() {
    const int fd = connect_unix();
    loop_.run_once(1000);  // accept, greet
    EXPECT_EQ(lines(fd), 1u);
    return fd;
  }
  int connect_unix() {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    path_.copy(a.sun_path, sizeof(a.sun_path) - 1);
    EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    fds_.push_back(fd);
    return fd;
  }

  /// A TCP listener on a free loopback port, handed to the publisher; returns the port.
  std::uint16_t add_tcp_listener() {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    EXPECT_EQ(::listen(fd, 64), 0);
    socklen_t len = sizeof(a);
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    publisher_.add_listener(Fd(fd), Transport::kTcp);
    return ntohs(a.sin_port);
  }
  int connect_tcp(std::uint16_t port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(port);
    EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    fds_.push_back(fd);
    return fd;
  }

  /// Turns the loop until nothing more happens (at most `limit` turns, none waits).
  void settle(int limit = 200) {
    for (int i = 0; i < limit; ++i)
      if (loop_.run_once(0) == 0 && !loop_.has_deferred()) return;
  }

  /// The whole text waiting on `fd` now.
  static std::string text(int fd) {
    std::string out;
    char buf[65536];
    for (;;) {
      const ssize_t got = ::recv(fd, buf, sizeof(buf), MSG_DONTWAIT);
      if (got <= 0) return out;
      out.append(buf, static_cast<std::size_t>(got));
    }
  }
  static bool closed_by_peer(int fd) {
    char c;
    return ::recv(fd, &c, 1, MSG_DONTWAIT) == 0;
  }
  [[nodiscard]] std::size_t log_lines_with(const std::string& what) const {
    std::istringstream in(log_.str());
    std::size_t n = 0;
    for (std::string line; std::getline(in, line);)
      n += line.find(what) != std::string::npos ? 1 : 0;
    return n;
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

  std::ostringstream log_;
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

std::string repeated(const std::string& line, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i)
    s += line;
  return s;
}

TEST_F(PublisherTurns, CommandsBeyondTheClientsRateWaitUnreadWhileOthersAreAnswered) {
  const int flood = connect_client();
  const int other = connect_client();
  send_all(flood, repeated("{\"cmd\":\"status\"}\n", 300));
  settle();
  const auto burst = static_cast<std::size_t>(Publisher::kCommandBurst);
  EXPECT_EQ(lines(flood), burst);  // the burst, then nothing however many turns pass
  EXPECT_FALSE(loop_.has_deferred());
  send_all(other, "{\"cmd\":\"status\"}\n");
  settle();
  EXPECT_EQ(lines(other), 1u);  // another client is not held up by the flood
  EXPECT_EQ(lines(flood), 0u);

  host_.now += 500'000'000;  // half a second earns half a second of commands
  publisher_.tick();
  settle();
  EXPECT_EQ(lines(flood), static_cast<std::size_t>(Publisher::kCommandsPerSecond / 2));
  host_.now += 10'000'000'000;  // the bucket holds one burst, not ten seconds' worth
  publisher_.tick();
  settle();
  EXPECT_EQ(lines(flood), burst);
  EXPECT_EQ(publisher_.clients(), 2u);
}

TEST_F(PublisherTurns, AStatusFloodDoesNotHoldBackAWatchersRecords) {
  std::vector<int> flood;
  for (int i = 0; i < 5; ++i)
    flood.push_back(connect_client());
  const int watcher = connect_client();
  send_all(watcher, "{\"cmd\":\"watch\"}\n");
  settle();
  ASSERT_EQ(lines(watcher), 1u);
  for (const int fd : flood)
    send_all(fd, repeated("{\"cmd\":\"status\"}\n", 1000));
  constexpr std::size_t kRecords = 200;
  std::size_t got = 0;
  for (std::size_t i = 0; i < kRecords; ++i) {
    Snapshot snap;
    snap.seq = i;
    snap.raw.t_ns = static_cast<std::int64_t>(i) * 1'000'000;
    publisher_.publish({&snap, 1});
    loop_.run_once(0);
    got += lines(watcher);
  }
  EXPECT_EQ(got, kRecords);  // one record per turn, every turn, flood or not
}

TEST_F(PublisherTurns, ATurnHandlesABoundedNumberOfLinesForAllClientsTogether) {
  std::vector<int> crowd;
  for (int i = 0; i < 8; ++i)
    crowd.push_back(connect_client());
  for (const int fd : crowd)
    send_all(fd, repeated("{\"cmd\":\"status\"}\n", Publisher::kLinesPerTurn));
  loop_.run_once(1000);
  std::size_t first = 0;
  for (const int fd : crowd)
    first += lines(fd);
  // Each client's own budget would allow 8 x 16 = 128 in one turn; the rest comes next turns.
  EXPECT_LE(first, Publisher::kLinesPerTurnAll);
  settle();
  std::size_t all = first;
  for (const int fd : crowd)
    all += lines(fd);
  EXPECT_EQ(all, crowd.size() * Publisher::kLinesPerTurn);
}

TEST_F(PublisherTurns, ARefusedControlCommandIsLoggedOncePerClientPerInterval) {
  const int a = connect_client();
  const int b = connect_client();
  send_all(a, repeated("{\"cmd\":\"reset\"}\n", 50));
  send_all(b, repeated("{\"cmd\":\"tare\"}\n", 50));
  settle();
  EXPECT_EQ(lines(a), 50u);  // every refusal is answered
  EXPECT_EQ(lines(b), 50u);
  EXPECT_EQ(log_lines_with("control commands are disabled"), 2u);  // one per client
  host_.now += LogLimiter::kDefaultIntervalNs;
  send_all(a, "{\"cmd\":\"reset\"}\n");
  publisher_.tick();
  settle();
  EXPECT_EQ(log_lines_with("control commands are disabled"), 3u);
  EXPECT_EQ(log_lines_with("(49 more like this suppressed)"), 1u);
}

TEST_F(PublisherTurns, AConnectionWithoutACompleteLineIsClosedAfterTheLineTimeout) {
  PublisherSettings s;
  s.line_timeout_ns = 5'000'000'000;
  publisher_.set_settings(s);
  const int silent = connect_client();
  const int partial = connect_client();
  const int watcher = connect_client();
  send_all(partial, "{\"cmd\":\"sta");
  send_all(watcher, "{\"cmd\":\"watch\"}\n{\"cmd\":");
  settle();
  EXPECT_EQ(lines(watcher), 1u);
  host_.now += 4'000'000'000;
  publisher_.tick();
  send_all(watcher, "\"status\"}\n");  // its second line completed in time
  settle();
  EXPECT_EQ(lines(watcher), 1u);
  EXPECT_EQ(publisher_.clients(), 3u);
  host_.now += 1'000'000'000;
  publisher_.tick();
  settle();
  EXPECT_TRUE(closed_by_peer(silent));
  EXPECT_TRUE(closed_by_peer(partial));
  EXPECT_EQ(publisher_.clients(), 1u);  // a watcher that sends nothing more stays
  host_.now += 100'000'000'000;
  publisher_.tick();
  settle();
  EXPECT_EQ(publisher_.clients(), 1u);
  EXPECT_EQ(log_lines_with("no complete command line"), 1u);  // the second one held back
}

TEST_F(PublisherTurns, TcpHasItsOwnCapAndLeavesTheReservedSlotsToLocalClients) {
  PublisherSettings s;
  s.max_clients = 8;
  s.max_tcp_clients = 6;
  s.reserved_local_clients = 3;
  publisher_.set_settings(s);
  const std::uint16_t port = add_tcp_listener();
  std::vector<int> tcp;
  for (int i = 0; i < 8; ++i)
    tcp.push_back(connect_tcp(port));
  settle();
  std::size_t refused = 0;
  for (const int fd : tcp)
    refused += text(fd).find("reserved_local_clients = 3") != std::string::npos ? 1 : 0;
  EXPECT_EQ(publisher_.clients(), 5u);  // 8 - 3 reserved
  EXPECT_EQ(refused, 3u);
  for (int i = 0; i < 3; ++i)
    connect_client();  // every local client gets a slot
  EXPECT_EQ(publisher_.clients(), 8u);

  s.reserved_local_clients = 0;
  s.max_clients = 20;
  publisher_.set_settings(s);
  tcp.clear();
  for (int i = 0; i < 3; ++i)
    tcp.push_back(connect_tcp(port));
  settle();
  EXPECT_EQ(publisher_.clients(), 9u);                    // the TCP cap of 6
  EXPECT_EQ(log_lines_with("refused a connection"), 1u);  // 5 refusals, one line
}

TEST_F(PublisherTurns, APeerCapRefusesTheSameUidBeyondIt) {
  PublisherSettings s;
  s.max_clients_per_peer = 2;
  publisher_.set_settings(s);
  connect_client();
  connect_client();
  const int third = connect_unix();
  settle();
  EXPECT_NE(text(third).find("socket.max_clients_per_peer = 2"), std::string::npos);
  EXPECT_EQ(publisher_.clients(), 2u);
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
