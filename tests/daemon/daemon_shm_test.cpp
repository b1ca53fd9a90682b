// SPDX-License-Identifier: MIT
// `"transport":"shm"` watches through the real daemon loop and its Unix socket: the ring's
// records are the socket's binary frames, every one arrives in order, watchers of the same
// stream share one ring, a stalled reader learns exactly what it missed while the daemon goes
// on, a reader process killed mid-read leaves the daemon and the other readers alone, TCP
// clients and clients that may not connect get no ring.
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon_harness.hpp"
#include "quatd/client/binary_frame.hpp"
#include "quatd/client/shm_ring.hpp"

namespace quatd::daemon::shm_e2e {
namespace {

using client::Connection;
using client::Message;
using nlohmann::json;
using testing::RunningDaemon;
using testing::ScriptedSource;
using testing::TempDir;

constexpr int kShmTimeoutMs = 5000;

json next_line(Connection& c) {
  const Message m = c.read_line(kShmTimeoutMs);
  if (m.kind != Message::Kind::kLine) return json{{"class", "NOTHING"}};
  return json::parse(m.data);
}

Connection greeted(RunningDaemon& d) {
  Connection c = d.connect();
  EXPECT_EQ(next_line(c)["class"], "VERSION");
  return c;
}

json status_of(Connection& c) {
  return json::parse(c.request(R"({"cmd":"status"})", "STATUS", kShmTimeoutMs));
}

std::unique_ptr<drivers::Source> shm_source(std::size_t n, const std::atomic<std::size_t>* gate,
                                            bool end = true) {
  return std::make_unique<ScriptedSource>(testing::turning_samples(n), 100, end, gate);
}

TEST(DaemonShm, TheRingCarriesTheSocketsFramesEveryOneInOrder) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 2;
  const std::size_t n = 3000;  // fewer than the ring's slots: nothing can be missed
  RunningDaemon d(cfg, shm_source(n, nullptr));
  Connection sock = greeted(d);
  sock.send_line(R"({"cmd":"watch","encoding":"binary"})");
  ASSERT_EQ(next_line(sock)["class"], "WATCH");
  Connection local = greeted(d);
  auto watch = local.watch_shm({}, kShmTimeoutMs);
  const json answer = json::parse(watch.answer);
  EXPECT_EQ(answer["transport"], "shm");
  EXPECT_EQ(answer["encoding"], "binary");
  EXPECT_EQ(answer["ring"]["frame_size"], 56);
  EXPECT_EQ(answer["ring"]["slot_size"], 64);
  EXPECT_EQ(answer["ring"]["slots"], 8192);
  EXPECT_EQ(answer["ring"]["header_size"], client::kRingHeaderSize);
  EXPECT_EQ(answer["ring"]["version"], client::kRingVersion);
  EXPECT_EQ(answer["ring"]["start"], 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Message m = sock.read(kShmTimeoutMs);
    ASSERT_EQ(m.kind, Message::Kind::kFrame) << i;
    ASSERT_TRUE(watch.reader.wait(kShmTimeoutMs)) << i;
    const auto bytes = watch.reader.next_bytes();
    ASSERT_TRUE(bytes) << i;
    ASSERT_EQ(std::string(reinterpret_cast<const char*>(bytes->data()), bytes->size()), m.data)
        << i;
  }
  EXPECT_EQ(watch.reader.missed(), 0u);
  // The END line comes over the socket; the daemon then closes the connection and the ring
  // ends with it.
  EXPECT_EQ(next_line(local)["class"], "END");
  EXPECT_FALSE(watch.reader.wait_next(kShmTimeoutMs));
  EXPECT_TRUE(watch.reader.ended());
  EXPECT_EQ(d.wait(10), 0);
}

TEST(DaemonShm, AReaderThatWaitsGetsEveryRecord) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 1;
  const std::size_t n = 20000;
  // At most 1000 samples ahead of the reader: with 8192 slots it cannot be lapped, however
  // loaded the machine is.
  std::atomic<std::size_t> gate{1000};
  RunningDaemon d(cfg, shm_source(n, &gate));
  Connection local = greeted(d);
  auto watch = local.watch_shm({}, kShmTimeoutMs);
  std::uint64_t got = 0;
  while (got < n) {
    const auto f = watch.reader.wait_next(kShmTimeoutMs);
    ASSERT_TRUE(f) << got;
    ASSERT_EQ(f->seq, got);
    ++got;
    gate = got + 1000;
  }
  EXPECT_EQ(watch.reader.missed(), 0u);
  EXPECT_EQ(d.wait(10), 0);
}

TEST(DaemonShm, AStalledReaderLearnsExactlyHowManyItMissedAndTheDaemonGoesOn) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 1;
  const std::size_t n = 30000;  // well over the ring's 8192 slots
  RunningDaemon d(cfg, shm_source(n, nullptr));
  Connection local = greeted(d);
  auto watch = local.watch_shm({}, kShmTimeoutMs);
  // The reader does not read: the daemon streams the whole replay and ends it anyway.
  EXPECT_EQ(next_line(local)["class"], "END");
  std::vector<std::uint64_t> seqs;
  while (const auto f = watch.reader.next())
    seqs.push_back(f->seq);
  ASSERT_FALSE(seqs.empty());
  EXPECT_EQ(seqs.back(), n - 1);
  for (std::size_t i = 1; i < seqs.size(); ++i)
    ASSERT_EQ(seqs[i], seqs[i - 1] + 1);
  EXPECT_EQ(watch.reader.missed(), seqs.front());
  EXPECT_EQ(watch.reader.missed() + seqs.size(), n);
  EXPECT_EQ(d.wait(10), 0);
}

TEST(DaemonShm, WatchersOfOneStreamShareARingThatLivesWhileOneWatches) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  std::atomic<std::size_t> gate{0};
  RunningDaemon d(cfg, shm_source(100, &gate, false));
  Connection a = greeted(d);
  Connection b = greeted(d);
  Connection e = greeted(d);
  auto ra = a.watch_shm({}, kShmTimeoutMs);
  auto rb = b.watch_shm({}, kShmTimeoutMs);
  client::WatchOptions euler;
  euler.format = client::FrameFormat::kEuler;
  auto re = e.watch_shm(euler, kShmTimeoutMs);
  EXPECT_EQ(json::parse(re.answer)["ring"]["frame_size"], 48);
  EXPECT_EQ(status_of(a)["shm_rings"], 2);
  // a leaves: b's ring lives on and goes on being written.
  a = Connection::connect_unix(dir.file("quatd.sock"));
  EXPECT_EQ(next_line(a)["class"], "VERSION");
  EXPECT_EQ(status_of(a)["shm_rings"], 2);
  gate = 10;
  for (std::uint64_t i = 0; i < 10; ++i) {
    const auto f = rb.reader.wait_next(kShmTimeoutMs);
    ASSERT_TRUE(f) << i;
    EXPECT_EQ(f->seq, i);
  }
  EXPECT_FALSE(ra.reader.ended());  // not ended: its ring is still b's
  // A watcher joining the ring now starts at the record after its answer, not at the ring's
  // first: the ten already written are neither read nor missed.
  Connection late = greeted(d);
  auto rl = late.watch_shm({}, kShmTimeoutMs);
  EXPECT_EQ(json::parse(rl.answer)["ring"]["start"], 10);
  EXPECT_FALSE(rl.reader.next());
  gate = 11;
  const auto eleventh = rl.reader.wait_next(kShmTimeoutMs);
  ASSERT_TRUE(eleventh);
  EXPECT_EQ(eleventh->seq, 10u);
  EXPECT_EQ(rl.reader.missed(), 0u);
  // The euler watcher turns to the socket: its ring goes, after the records it had.
  e.send_line(R"({"cmd":"watch","encoding":"binary"})");
  EXPECT_EQ(status_of(e)["shm_rings"], 1);
  std::uint64_t euler_records = 0;
  while (re.reader.next())
    ++euler_records;
  EXPECT_EQ(euler_records, 11u);
  EXPECT_FALSE(re.reader.wait_next(kShmTimeoutMs));
  EXPECT_TRUE(re.reader.ended());
}

TEST(DaemonShm, ShmIsRefusedOverTcpAndWithJson) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.listen = "127.0.0.1:" + std::to_string(testing::free_tcp_port());
  RunningDaemon d(cfg, shm_source(10, nullptr, false));
  Connection tcp = Connection::connect_tcp(cfg.listen);
  EXPECT_EQ(next_line(tcp)["class"], "VERSION");
  try {
    tcp.watch_shm({}, kShmTimeoutMs);
    ADD_FAILURE() << "a TCP client got a ring";
  } catch (const std::runtime_error& err) {
    EXPECT_NE(std::string(err.what()).find("not over TCP"), std::string::npos) << err.what();
  }
  EXPECT_EQ(tcp.take_fd(), -1);
  Connection local = greeted(d);
  local.send_line(R"({"cmd":"watch","transport":"shm","encoding":"json"})");
  const json e = next_line(local);
  EXPECT_EQ(e["class"], "ERROR");
  EXPECT_NE(e["message"].get<std::string>().find("binary frames only"), std::string::npos);
  EXPECT_EQ(local.take_fd(), -1);
  EXPECT_EQ(status_of(local)["shm_rings"], 0);
}

// In a child process as another user (or, not being root, with a mode that shuts out even the
// owner): whether it can connect and watch, as the exit status (0 got a ring, 3 could not
// connect, anything else something else).
int shm_child_status(const std::string& socket, bool become_nobody) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (become_nobody && (::setgid(65534) != 0 || ::setuid(65534) != 0)) std::_Exit(10);
    try {
      Connection c = Connection::connect_unix(socket);
      c.expect_greeting(kShmTimeoutMs);
      auto w = c.watch_shm({}, kShmTimeoutMs);
      std::_Exit(w.reader.geometry().slot_count > 0 ? 0 : 11);
    } catch (const std::system_error& e) {
      std::_Exit(e.code().value() == EACCES ? 3 : 12);
    } catch (...) {
      std::_Exit(13);
    }
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100;
}

TEST(DaemonShm, AClientWithoutPermissionToConnectGetsNoRing) {
  TempDir dir;
  std::filesystem::permissions(
      dir.path(), std::filesystem::perms::owner_all | std::filesystem::perms::group_read |
                      std::filesystem::perms::group_exec | std::filesystem::perms::others_read |
                      std::filesystem::perms::others_exec);
  const bool root = ::geteuid() == 0;
  auto cfg = testing::test_config(dir);
  // As root the other user is nobody and the socket is the owner's only (root passes any
  // mode); otherwise the mode shuts out the owner too.
  cfg.socket_mode = root ? 0600 : 0000;
  {
    RunningDaemon d(cfg, shm_source(10, nullptr, false));
    const std::string sock = dir.file("quatd.sock");
    for (int i = 0; i < 500 && !std::filesystem::exists(sock); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    EXPECT_EQ(shm_child_status(sock, root), 3);
  }
  // The same child with a socket open to everyone does get its ring: the refusal above is the
  // socket's permission, nothing else.
  cfg.socket_mode = 0666;
  RunningDaemon d(cfg, shm_source(10, nullptr, false));
  const std::string sock = dir.file("quatd.sock");
  for (int i = 0; i < 500 && !std::filesystem::exists(sock); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(shm_child_status(sock, root), 0);
}

TEST(DaemonShm, AReaderProcessKilledMidReadLeavesTheDaemonAndOtherReadersAlone) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 2;
  const std::size_t n = 20000;
  std::atomic<std::size_t> gate{1000};
  RunningDaemon d(cfg, shm_source(n, &gate));
  Connection local = greeted(d);
  auto watch = local.watch_shm({}, kShmTimeoutMs);
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      Connection c = Connection::connect_unix(dir.file("quatd.sock"));
      c.expect_greeting(kShmTimeoutMs);
      auto w = c.watch_shm({}, kShmTimeoutMs);
      bool told = false;
      for (;;) {
        if (w.reader.wait_next(kShmTimeoutMs) && !told) {
          const char r = 'r';
          told = ::write(ready[1], &r, 1) == 1;
        }
      }
    } catch (...) {
      std::_Exit(2);
    }
  }
  ::close(ready[1]);
  std::uint64_t got = 0;
  bool killed = false;
  while (got < n) {
    const auto f = watch.reader.wait_next(kShmTimeoutMs);
    ASSERT_TRUE(f) << got;
    ASSERT_EQ(f->seq, got);
    ++got;
    gate = got + 1000;
    if (!killed && got == 5000) {
      char r = 0;
      ASSERT_EQ(::read(ready[0], &r, 1), 1);  // the child is reading
      ASSERT_EQ(::kill(child, SIGKILL), 0);
      int status = 0;
      ASSERT_EQ(::waitpid(child, &status, 0), child);
      killed = true;
    }
  }
  ::close(ready[0]);
  EXPECT_TRUE(killed);
  EXPECT_EQ(watch.reader.missed(), 0u);
  EXPECT_EQ(next_line(local)["class"], "END");
  EXPECT_EQ(d.wait(10), 0);
}

}  // namespace
}  // namespace quatd::daemon::shm_e2e
