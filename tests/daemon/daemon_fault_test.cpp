// SPDX-License-Identifier: MIT
// Faults injected into the real quatd executable: crafted logs with non-finite, absurd and
// saturated samples and timestamps that repeat, go back or jump; hundreds of hostile clients
// (never reading, leaving mid-stream, flooding commands, over-long lines, binary garbage) and
// SIGTERM while they are connected; the TCP listener's loopback default; refusing root. The
// daemon must keep running and serving, say what happened in `status`, keep its memory flat
// (VmRSS, generous bound: no timing) and close every client cleanly. Every wait is bounded.
#include <fcntl.h>
#include <grp.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../drivers/pty_pair.hpp"
#include "daemon_probe.hpp"
#include "daemon_process.hpp"
#include "e2e_client.hpp"
#include "quatd/client/binary_frame.hpp"
#include "quatd/client/connection.hpp"
#include "quatd/daemon/config.hpp"
#include "quatd/daemon/protocol.hpp"
#include "quatd/drivers/protocols/imuf.hpp"
#include "run_process.hpp"

namespace quatd::daemon {
namespace {

using client::Connection;
using client::Message;
using nlohmann::json;
using testing::all_finite_numbers;
using testing::child_env;
using testing::ChildProcess;
using testing::connect_when_ready;
using testing::expect_stream_end;
using testing::quatd_args;
using testing::read_json;
using testing::read_records;
using testing::rss_kib;
using testing::status;
using testing::status_until;
using testing::TempDir;
using testing::watch;

constexpr int kTimeoutMs = 10000;
const std::string kLog = QUATD_SOURCE_DIR "/data/broad_21_fast_combined_30-60s.csv";

// The first `rows` rows of the bundled excerpt with faults written into them: the returned
// text is a valid log (the reader accepts nan/inf values and repeated times; a time going back
// is a format error that ends a replay, so that fault comes through the serial test instead).
std::string faulty_log(int rows) {
  std::ifstream in(kLog);
  std::ostringstream out;
  std::string line;
  int row = 0;
  double last_t = 0.0;
  double offset = 0.0;
  while (std::getline(in, line) && row < rows) {
    if (line.empty() || line[0] == '#' || line[0] == 't') {
      out << line << '\n';
      continue;
    }
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');)
      f.push_back(cell);
    const int k = row % 500;       // the faults repeat every 500 rows
    if (k == 300) offset += 30.0;  // a jump forward by 30 s, kept by the later rows
    double t = std::stod(f[0]) + offset;
    if (k == 100) f[1] = "nan";                                     // gyro NaN
    if (k == 110) f[4] = "inf";                                     // accel +inf
    if (k == 120) f[9] = "-inf";                                    // mag -inf
    if (k == 130) f[2] = "1e300";                                   // absurd gyro
    if (k == 140) f[4] = f[5] = f[6] = "1e30";                      // absurd accel
    if (k == 150) f[1] = f[2] = f[3] = "34.9";                      // saturated ±2000 °/s
    if (k == 151) f[4] = f[5] = f[6] = "-156.9";                    // saturated ±16 g
    if (k == 160) f[1] = f[2] = f[3] = f[4] = f[5] = f[6] = "nan";  // everything NaN
    if (k >= 200 && k < 205) t = last_t;                            // repeated times
    out << std::to_string(t);
    for (std::size_t i = 1; i < f.size(); ++i)
      out << ',' << f[i];
    out << '\n';
    last_t = t;
    ++row;
  }
  return out.str();
}

TEST(DaemonFaults, NonFiniteAbsurdSamplesAndBadTimesNeverReachAPublishedOrientation) {
  TempDir dir;
  const std::string log = dir.write("faulty.csv", faulty_log(2000));
  const std::string sock = dir.file("q.sock");
  ChildProcess d(quatd_args(sock, "replay:" + log + "?speed=0&time=log",
                            {"--wait-clients", "5", "--queue-records", "0", "--queue-bytes",
                             "200000000", "--drain-timeout", "30"}),
                 child_env(), dir.file("quatd.log"));
  std::vector<Connection> json_clients;
  for (const char* format : {"quaternion", "matrix", "euler", "raw"})
    json_clients.push_back(
        watch(sock, std::string(R"({"cmd":"watch","format":")") + format + "\"}"));
  Connection binary = watch(sock, R"({"cmd":"watch","encoding":"binary"})");

  // Each client reads exactly the 2000 records first: the daemon drains every queue before it
  // closes any connection, so reading one to its end first would wait for the others.
  constexpr std::size_t kRows = 2000;
  const char* fields[] = {"q", "R", "euler"};
  for (int c = 0; c < 3; ++c) {
    std::size_t rejected = 0;
    for (std::size_t n = 0; n < kRows; ++n) {
      const Message m = json_clients[c].read_line(kTimeoutMs);
      ASSERT_EQ(m.kind, Message::Kind::kLine) << fields[c] << " record " << n;
      const json j = json::parse(m.data);
      ASSERT_TRUE(all_finite_numbers(j[fields[c]])) << "record " << n << ": " << m.data;
      for (const auto& flag : j["flags"])
        rejected += flag == "rejected";
    }
    // Per 500 rows: 4 non-finite rows and 5 repeated times.
    EXPECT_GE(rejected, 4u * 9u) << fields[c];
  }
  for (std::size_t n = 0; n < kRows; ++n) {
    const Message m = json_clients[3].read_line(kTimeoutMs);
    ASSERT_EQ(m.kind, Message::Kind::kLine) << "raw record " << n;
    // Raw samples are published as delivered (non-finite values as null).
    ASSERT_EQ(json::parse(m.data)["class"], "SAMPLE");
  }
  for (std::size_t n = 0; n < kRows; ++n) {
    const Message m = binary.read(kTimeoutMs);
    ASSERT_EQ(m.kind, Message::Kind::kFrame) << "frame " << n;
    const auto f =
        client::decode_frame({reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()});
    ASSERT_TRUE(f);
    for (std::size_t i = 0; i < f->count; ++i)
      ASSERT_TRUE(std::isfinite(f->values[i])) << "frame " << n;
  }
  // Nothing more but the END of the stream, and every connection is closed once all are
  // drained.
  for (auto* c : {&json_clients[0], &json_clients[1], &json_clients[2], &json_clients[3], &binary})
    expect_stream_end(*c, "source ended");
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

TEST(DaemonFaults, StatusCountsRejectedSamplesAndReinitialisationsOfAFaultyLoop) {
  TempDir dir;
  const std::string log = dir.write("faulty.csv", faulty_log(1000));
  const std::string sock = dir.file("q.sock");
  ChildProcess d(
      quatd_args(sock, "replay:" + log + "?speed=0&loop=1&time=log", {"--wait-clients", "1"}),
      child_env(), dir.file("quatd.log"));
  Connection c = watch(sock, R"({"cmd":"watch","encoding":"binary"})");
  for (int i = 0; i < 5000; ++i) {
    const Message m = c.read(kTimeoutMs);
    ASSERT_EQ(m.kind, Message::Kind::kFrame);
    const auto f =
        client::decode_frame({reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()});
    ASSERT_TRUE(f);
    for (std::size_t k = 0; k < f->count; ++k)
      ASSERT_TRUE(std::isfinite(f->values[k])) << "frame " << i;
  }
  const json s = status(c);
  EXPECT_GT(s["filter"]["rejected_samples"].get<long>(), 0) << s.dump();
  EXPECT_GT(s["filter"]["reinitialisations"].get<long>(), 0) << s.dump();
  EXPECT_TRUE(d.running());
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

// One hostile client of the kind `i % 5` selects; it stays connected until the round ends.
Connection hostile(const std::string& sock, int i, std::mt19937& rng) {
  Connection c = Connection::connect_unix(sock);
  switch (i % 5) {
    case 0:  // watches and never reads
      c.send_line(R"({"cmd":"watch","encoding":"binary","format":"matrix"})");
      break;
    case 1:  // watches, reads a little, then leaves with records in flight
      c.send_line(R"({"cmd":"watch"})");
      break;
    case 2: {  // a flood of commands it never reads the answers to
      std::string flood;
      for (int k = 0; k < 300; ++k)
        flood += k % 2 ? R"({"cmd":"status"})"
                         "\n"
                       : R"({"cmd":"poll"})"
                         "\n";
      c.send_raw(flood);
      break;
    }
    case 3:  // an over-long line (the daemon closes this connection only)
      c.send_raw(std::string(6000, 'x'));
      break;
    default: {  // binary garbage, NULs and newlines included
      std::string junk(2048, '\0');
      for (auto& ch : junk)
        ch = static_cast<char>(rng() & 0xFF);
      c.send_raw(junk);
    }
  }
  return c;
}

TEST(DaemonFaults, HundredsOfHostileClientsLeaveTheStreamTheCountsAndTheMemoryIntact) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  ChildProcess d(
      quatd_args(sock, "replay:" + kLog + "?speed=1&loop=1",
                 {"--max-clients", "400", "--queue-records", "64", "--drain-timeout", "1"}),
      child_env(), dir.file("quatd.log"));
  Connection good = watch(sock, R"({"cmd":"watch","format":"euler"})");
  std::mt19937 rng(7);
  long rss_after_first = 0;
  constexpr int kRounds = 4;
  constexpr int kClients = 300;
  std::vector<Connection> last;
  for (int round = 0; round < kRounds; ++round) {
    std::vector<Connection> crowd;
    for (int i = 0; i < kClients; ++i)
      crowd.push_back(hostile(sock, i, rng));
    for (int i = 1; i < kClients; i += 5)
      (void)crowd[i].read(kTimeoutMs);  // the greeting or a first record, then gone
    for (int k = 0; k < 50; ++k)
      ASSERT_EQ(read_json(good)["class"], "ORIENTATION") << "round " << round;
    const json s = status(good);
    // Not "streaming" exactly: on a slow machine (or under a sanitizer) answering the floods
    // can hold samples back for longer than stale_after_s, which is "stale", and correct.
    EXPECT_TRUE(s["state"] == "streaming" || s["state"] == "stale") << s.dump();
    EXPECT_LE(s["clients"].get<int>(), kClients + 1);
    if (round == kRounds - 1) {
      last = std::move(crowd);
      break;
    }
    crowd.clear();
    // The daemon forgets closed clients: only `good` remains (bounded wait).
    int clients = -1;
    for (int tries = 0; tries < 200 && clients != 1; ++tries) {
      clients = status(good)["clients"].get<int>();
      if (clients != 1) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_EQ(clients, 1) << "round " << round;
    if (round == 0) rss_after_first = rss_kib(d.pid());
  }
  const long rss_end = rss_kib(d.pid());
  ASSERT_GT(rss_after_first, 0);
  // Three more rounds of 300 clients: a leak of even 100 KiB per client would show.
  EXPECT_LT(rss_end - rss_after_first, 64 * 1024)
      << "VmRSS " << rss_after_first << " KiB → " << rss_end << " KiB";

  // SIGTERM with 300 hostile clients still connected: every connection ends, cleanly.
  d.signal(SIGTERM);
  Message m;
  do {
    m = good.read(kTimeoutMs);
  } while (m.kind == Message::Kind::kLine || m.kind == Message::Kind::kFrame);
  EXPECT_EQ(m.kind, Message::Kind::kClosed);
  std::size_t closed = 0;
  for (auto& c : last) {
    Message x;
    int guard = 0;
    do {
      x = c.read(kTimeoutMs);
    } while ((x.kind == Message::Kind::kLine || x.kind == Message::Kind::kFrame) &&
             ++guard < 100000);
    closed += x.kind == Message::Kind::kClosed;
  }
  EXPECT_EQ(closed, last.size());
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

std::size_t open_fds(pid_t pid) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd"))
    ++n;
  return n;
}

std::size_t lines_with(const std::string& text, const std::string& what) {
  std::istringstream in(text);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);)
    n += line.find(what) != std::string::npos ? 1 : 0;
  return n;
}

/// A connection that the daemon may or may not have accepted yet (no greeting is read).
int raw_connect(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  path.copy(a.sun_path, sizeof(a.sun_path) - 1);
  [[maybe_unused]] const int rc = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  return fd;
}

// At the fd limit accept() failed with EMFILE on every turn: the loop spun and logged each
// failure (tens of thousands of lines a second). Now the listener pauses and the warning is
// rate-limited; once descriptors free up the waiting connections are served.
TEST(DaemonLimits, AtTheFdLimitTheListenerBacksOffLogsLittleAndServesAgain) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  ChildProcess d(quatd_args(sock, "replay:" + kLog + "?loop=1", {"--max-clients", "200"}),
                 child_env(), dir.file("quatd.log"));
  Connection good = watch(sock, R"({"cmd":"watch","rate":50})");
  const auto limit = static_cast<rlim_t>(open_fds(d.pid()) + 4);
  const rlimit lim{limit, limit};
  ASSERT_EQ(::prlimit(d.pid(), RLIMIT_NOFILE, &lim, nullptr), 0);
  std::vector<int> held;
  for (int i = 0; i < 40; ++i)
    held.push_back(raw_connect(sock));
  // A while at the limit, measured in the good client's records (no clock).
  for (int k = 0; k < 100; ++k)
    ASSERT_EQ(read_json(good)["class"], "ORIENTATION") << k;
  EXPECT_EQ(status(good)["class"], "STATUS");
  const std::size_t accept_lines = lines_with(d.log(), "accept:");
  EXPECT_GE(accept_lines, 1u);
  EXPECT_LE(accept_lines, 3u) << "one line per 10 s is allowed";
  for (const int fd : held)
    ::close(fd);
  Connection fresh = connect_when_ready(sock);
  EXPECT_EQ(read_json(fresh)["class"], "VERSION");
  EXPECT_EQ(status(fresh)["class"], "STATUS");
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

// With stderr on a pipe that nobody reads, the daemon blocked in write() once the pipe was
// full and every client froze. Its log lines are now dropped (and counted) instead.
TEST(DaemonLimits, StderrOnAFullPipeThatNobodyReadsDoesNotStopTheDaemon) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  int p[2];
  ASSERT_EQ(::pipe2(p, O_CLOEXEC), 0);
  ::fcntl(p[1], F_SETPIPE_SZ, 4096);  // one page: filled by a few dozen lines
  // At debug level each connection logs two lines ("connected", "closed"): 200 of them are
  // far more than the pipe holds.
  ChildProcess d(quatd_args(sock, "replay:" + kLog + "?loop=1", {"--log-level", "debug"}),
                 child_env(), dir.file("unused.log"), std::nullopt, p[1]);
  ::close(p[1]);
  Connection good = watch(sock, R"({"cmd":"watch","rate":100})");
  for (int i = 0; i < 200; ++i) {
    Connection c = connect_when_ready(sock);
    ASSERT_EQ(read_json(c)["class"], "VERSION") << "connection " << i;
  }
  for (int k = 0; k < 100; ++k)
    ASSERT_EQ(read_json(good)["class"], "ORIENTATION") << k;
  EXPECT_EQ(status(good)["class"], "STATUS");
  // Read the pipe empty: the next line that gets through says how many were lost.
  ::fcntl(p[0], F_SETFL, O_NONBLOCK);
  char buf[65536];
  while (::read(p[0], buf, sizeof(buf)) > 0) {
  }
  {
    Connection once = connect_when_ready(sock);
    EXPECT_EQ(read_json(once)["class"], "VERSION");  // accepted, so its line was logged
  }
  EXPECT_EQ(status(good)["class"], "STATUS");  // after the close was logged
  std::string after;
  for (ssize_t n; (n = ::read(p[0], buf, sizeof(buf))) > 0;)
    after.append(buf, static_cast<std::size_t>(n));
  EXPECT_NE(after.find("log lines dropped: stderr was full]"), std::string::npos) << after;
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0);
  ::close(p[0]);
}

// An IMUF device on a pty that the test writes, replaced by a fresh pty at the same path.
class FakeSerialDevice {
 public:
  explicit FakeSerialDevice(std::string link) : link_(std::move(link)) { plug(); }
  void plug() {
    pty_ = std::make_unique<testing::PtyPair>();
    pty_->close_slave();  // the daemon opens the slave by its path
    // A daemon forked later must not inherit the master: its copy would keep the pty alive
    // and the unplug would go unnoticed.
    ::fcntl(pty_->master(), F_SETFD, FD_CLOEXEC);
    const std::string tmp = link_ + ".new";
    std::filesystem::remove(tmp);
    std::filesystem::create_symlink(pty_->slave_path(), tmp);
    std::filesystem::rename(tmp, link_);
    encoder_ = drivers::protocols::imuf::make_encoder({});
    bytes_.clear();
  }
  void unplug() { pty_->close_master(); }
  /// Writes `n` samples at 200 Hz device time.
  bool send(int n) {
    std::vector<std::uint8_t> b;
    for (int i = 0; i < n; ++i) {
      drivers::protocols::DeviceSample s;
      t_us_ += 5000;
      s.t_dev_ns = t_us_ * 1000;
      s.gyro = {0.01, -0.02, 0.03};
      s.accel = {0.1, 0.2, 9.8};
      encoder_->encode(s, b);
    }
    return pty_->write_all(b);
  }
  /// Samples IMUF can carry but no sensor should send: NaN, infinities, absurd magnitudes; then
  /// a device clock that goes back 2 s (a device restart) and one that jumps 20 s ahead.
  bool send_bad_values_and_times() {
    const double nan = std::nan("");
    const double inf = std::numeric_limits<double>::infinity();
    const fusion::Vec3 bad[][2] = {{{nan, 0, 0}, {0, 0, 9.8}},
                                   {{0, 0, 0}, {inf, 0, 9.8}},
                                   {{-inf, nan, 0}, {0, 0, -inf}},
                                   {{1e30, -1e30, 1e30}, {3e38, 0, 9.8}},
                                   {{34.9, 34.9, -34.9}, {156.9, -156.9, 156.9}}};
    std::vector<std::uint8_t> b;
    for (const auto& v : bad) {
      drivers::protocols::DeviceSample s;
      t_us_ += 5000;
      s.t_dev_ns = t_us_ * 1000;
      s.gyro = v[0];
      s.accel = v[1];
      encoder_->encode(s, b);
    }
    t_us_ -= 2'000'000;
    if (!pty_->write_all(b) || !send(20)) return false;
    t_us_ += 20'000'000;
    return send(20);
  }
  /// Half of a frame: the device vanishes in the middle of it.
  bool send_half_frame() {
    std::vector<std::uint8_t> b;
    drivers::protocols::DeviceSample s;
    s.t_dev_ns = (t_us_ + 5000) * 1000;
    encoder_->encode(s, b);
    b.resize(b.size() / 2);
    return pty_->write_all(b);
  }
  bool send_raw(const std::vector<std::uint8_t>& b) { return pty_->write_all(b); }

 private:
  std::string link_;
  std::unique_ptr<testing::PtyPair> pty_;
  std::unique_ptr<drivers::protocols::Encoder> encoder_;
  std::vector<std::uint8_t> bytes_;
  std::int64_t t_us_ = 1'000'000;
};

/// Feeds `n` samples in small bursts, reading the client's records between them; returns how
/// many records the client received. It stops early once all `n` are in; otherwise it waits
/// for a pause of half a second, long enough on a loaded machine for the daemon to catch up.
std::size_t feed_and_read(FakeSerialDevice& dev, Connection& c, int n) {
  std::size_t got = 0;
  const auto want = static_cast<std::size_t>(n);
  for (int i = 0; i < n; i += 20) {
    EXPECT_TRUE(dev.send(20));
    got += read_records(c, 20, want - std::min(got, want));
  }
  return got + read_records(c, 500, want - std::min(got, want));
}

TEST(DaemonFaults, SerialDeviceThatVanishesMidFrameStallsAndSendsGarbageIsSurvived) {
  TempDir dir;
  const std::string link = dir.file("imu");
  FakeSerialDevice dev(link);
  const std::string sock = dir.file("q.sock");
  ChildProcess d(
      quatd_args(
          sock,
          "serial:" + link + "?protocol=imuf&reconnect_min_s=0.05&reconnect_max_s=0.2&reopen=any",
          {"--queue-records", "0", "--queue-bytes", "100000000"}),
      child_env(), dir.file("quatd.log"));
  Connection c = watch(sock, R"({"cmd":"watch"})");
  long rss_first = 0;
  constexpr int kCycles = 6;
  for (int cycle = 0; cycle < kCycles; ++cycle) {
    EXPECT_GT(feed_and_read(dev, c, 400), 300u) << "cycle " << cycle << "\n" << d.log();

    // Garbage and a corrupted frame: counted, the stream goes on.
    std::mt19937 rng(static_cast<unsigned>(cycle));
    std::vector<std::uint8_t> junk(300);
    for (auto& b : junk)
      b = static_cast<std::uint8_t>(rng());
    ASSERT_TRUE(dev.send_raw(junk));
    EXPECT_GT(feed_and_read(dev, c, 100), 60u) << "cycle " << cycle;
    const json counted = status_until(c, [](const json& s) { return s["bad_frames"] > 0; });
    EXPECT_GT(counted["bad_frames"].get<long>(), 0) << counted.dump();

    // Non-finite and absurd values, the device clock going back and jumping ahead.
    ASSERT_TRUE(dev.send_bad_values_and_times());
    EXPECT_GT(feed_and_read(dev, c, 100), 60u) << "cycle " << cycle;
    const json after = status(c);
    EXPECT_GT(after["filter"]["rejected_samples"].get<long>(), 0) << after.dump();

    // The device stops sending: stale, then it resumes.
    const json quiet = status_until(c, [](const json& s) { return s["stale"] == true; });
    EXPECT_EQ(quiet["stale"], true) << quiet.dump();
    EXPECT_GT(feed_and_read(dev, c, 100), 60u) << "cycle " << cycle;

    // Unplugged in the middle of a frame, then plugged back in at the same path.
    const long reconnects = status(c)["source"]["counters"].value("reconnects", 0L);
    ASSERT_TRUE(dev.send_half_frame());
    dev.unplug();
    const json gone =
        status_until(c, [](const json& s) { return s["source"]["state"] == "reconnecting"; });
    EXPECT_EQ(gone["source"]["state"], "reconnecting") << gone.dump();
    EXPECT_GT(gone["source"]["counters"].value("reconnects", 0L), reconnects) << gone.dump();
    dev.plug();
    const json back =
        status_until(c, [](const json& s) { return s["source"]["state"] != "reconnecting"; });
    EXPECT_NE(back["source"]["state"], "reconnecting") << back.dump();
    if (cycle == 0) rss_first = rss_kib(d.pid());
  }
  EXPECT_GT(feed_and_read(dev, c, 200), 150u);
  EXPECT_TRUE(d.running());
  const long rss_end = rss_kib(d.pid());
  EXPECT_LT(rss_end - rss_first, 32 * 1024)
      << "VmRSS " << rss_first << " KiB → " << rss_end << " KiB";
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

// Found by fuzz/command_fuzz.cpp (input in fuzz/corpus/command/rate_overflow.txt): a number
// beyond a double made the JSON parser throw out of parse_command and stopped the daemon.
TEST(FuzzRegression, ANumberBeyondADoubleIsAnErrorReplyAndTheDaemonGoesOn) {
  const auto cmd = parse_command(R"({"cmd":"watch","rate":1e309})");
  ASSERT_FALSE(cmd);
  EXPECT_NE(cmd.error().find("out of range"), std::string::npos) << cmd.error();
  EXPECT_FALSE(parse_command(R"({"cmd":"set_heading","deg":-1e400})"));

  TempDir dir;
  const std::string sock = dir.file("q.sock");
  ChildProcess d(quatd_args(sock, "replay:" + kLog + "?loop=1"), child_env(),
                 dir.file("quatd.log"));
  Connection c = connect_when_ready(sock);
  ASSERT_EQ(read_json(c)["class"], "VERSION");
  c.send_line(R"({"cmd":"watch","rate":1e309})");
  const json reply = read_json(c);
  EXPECT_EQ(reply["class"], "ERROR") << reply.dump();
  c.send_line(R"({"cmd":"watch"})");
  EXPECT_EQ(read_json(c)["class"], "WATCH");
  EXPECT_EQ(read_json(c)["class"], "ORIENTATION");
  EXPECT_TRUE(d.running());
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

// Found by fuzz/imuf_fuzz.cpp (input in fuzz/corpus/imuf/time_overflow.bin): a frame with a
// valid CRC and a device time near 2^63 µs overflowed the conversion to nanoseconds (undefined
// behaviour). It is now a bad frame, counted as `bad_time`, and the next frame is fine.
TEST(FuzzRegression, AnImufDeviceTimeBeyondSignedNanosecondsIsABadFrame) {
  namespace imuf = drivers::protocols::imuf;
  drivers::protocols::DeviceSample s;
  s.gyro = {0.1, 0.2, 0.3};
  s.accel = {0.0, 0.0, 9.8};
  imuf::FrameHeader h;
  h.type = imuf::kSample;
  h.t_dev_us = 7598734091381248782ULL;
  std::vector<std::uint8_t> bytes = imuf::encode_frame(h, imuf::sample_payload(s, 0));
  h.seq = 1;
  h.t_dev_us = 1000;
  const auto good = imuf::encode_frame(h, imuf::sample_payload(s, 0));
  bytes.insert(bytes.end(), good.begin(), good.end());
  auto p = imuf::make_parser({});
  std::vector<drivers::protocols::DeviceSample> out;
  p->feed(bytes, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].t_dev_ns, 1'000'000);
  EXPECT_EQ(p->bad_frames(), 1u);
  std::uint64_t bad_time = 0;
  for (const auto& c : p->counters())
    if (c.name == "bad_time") bad_time = c.value;
  EXPECT_EQ(bad_time, 1u);
}

TEST(DaemonSecurity, AListenAddressOfOnlyAPortBindsLoopback) {
  EXPECT_EQ(parse_host_port("2947", "socket.listen").host, "127.0.0.1");
  EXPECT_EQ(parse_host_port("2947", "socket.listen").port, 2947);
  EXPECT_EQ(parse_host_port(":2948", "socket.listen").host, "127.0.0.1");
  EXPECT_EQ(parse_host_port(":2948", "socket.listen").port, 2948);
  EXPECT_EQ(parse_host_port("0.0.0.0:2949", "socket.listen").host, "0.0.0.0");
  EXPECT_THROW(parse_host_port("", "socket.listen"), ConfigError);
  EXPECT_THROW(parse_host_port(":", "socket.listen"), ConfigError);
  EXPECT_THROW(parse_host_port("99999", "socket.listen"), ConfigError);
}

TEST(DaemonSecurity, SocketIsGroupReadableOnlyAndOwnedByTheConfiguredGroup) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  // As root any group can be given (a different one proves the chown); otherwise our own.
  const group* g = ::geteuid() == 0 ? ::getgrnam("nogroup") : ::getgrgid(::getegid());
  if (g == nullptr) g = ::getgrgid(::getegid());
  ASSERT_NE(g, nullptr);
  const std::string group_name = g->gr_name;
  const gid_t gid = g->gr_gid;
  ChildProcess d(quatd_args(sock, "replay:" + kLog + "?loop=1", {"--socket-group", group_name}),
                 child_env(), dir.file("quatd.log"));
  Connection c = connect_when_ready(sock);
  struct stat st {};
  ASSERT_EQ(::stat(sock.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0660u);  // the default mode
  EXPECT_EQ(st.st_gid, gid);
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

TEST(DaemonSecurity, RefusesToRunAsRootUnlessAllowed) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root (CI runs the suite as root)";
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  const auto r = testing::run_process(
      {QUATD_PATH, "--source", "replay:" + kLog, "--socket", sock, "--log-target", "stderr"}, 20);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("refusing to run as root"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(sock));
}

}  // namespace
}  // namespace quatd::daemon
