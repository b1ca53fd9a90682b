// SPDX-License-Identifier: MIT
// The real quatd executable on a replay of the bundled BROAD excerpt: records compared with
// `quatctl fuse` on the same log, quatctl record, signals, socket activation, sd_notify and
// exit statuses. Every wait is bounded; nothing asserts on timing.
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon_harness.hpp"
#include "daemon_process.hpp"
#include "e2e_client.hpp"
#include "quatd/client/binary_frame.hpp"
#include "quatd/daemon/frames.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"
#include "run_process.hpp"

namespace quatd::daemon {
namespace {

using client::Connection;
using client::Message;
using nlohmann::json;
using testing::ChildProcess;
using testing::connect_when_ready;
using testing::expect_stream_end;
using testing::quatd_args;
using testing::read_json;
using testing::records_until_end;
using testing::TempDir;
using testing::watch;

constexpr int kTimeoutMs = 10000;
const std::string kLog = QUATD_SOURCE_DIR "/data/broad_21_fast_combined_30-60s.csv";

/// A replay at speed 0 that starts once `clients` watch. At speed 0 the daemon runs ahead of
/// any reader: queues big enough for the whole log make runs deterministic (with the default
/// limits a slow reader would lose its oldest records, as any slow client does), and so does a
/// drain at the end that waits for the slowest reader (the default 5 s is shorter than a
/// sanitizer build's test takes to read five streams of the whole log on a busy machine).
std::vector<std::string> batch_replay(const std::string& socket, int clients,
                                      std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {"--wait-clients",  std::to_string(clients),
                                "--queue-records", "0",
                                "--queue-bytes",   "100000000",
                                "--drain-timeout", "600"};
  a.insert(a.end(), extra.begin(), extra.end());
  return quatd_args(socket, "replay:" + kLog + "?speed=0", a);
}

std::vector<fusion::Quaternion> fuse_reference(const TempDir& dir) {
  const std::string out = dir.file("fused.csv");
  const auto r = testing::run_process({QUATCTL_PATH, "fuse", kLog, "-o", out, "-q"}, 60);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  recording::ReaderOptions opts;
  opts.require_imu_columns = false;
  recording::Reader reader(out, opts);
  std::vector<fusion::Quaternion> q;
  while (const auto* row = reader.next())
    q.push_back({row->value(1), row->value(2), row->value(3), row->value(4)});
  return q;
}

void expect_quaternion_near(const fusion::Quaternion& a, const fusion::Quaternion& b,
                            std::size_t i) {
  ASSERT_NEAR(a.w, b.w, 1e-9) << "record " << i;
  ASSERT_NEAR(a.x, b.x, 1e-9) << "record " << i;
  ASSERT_NEAR(a.y, b.y, 1e-9) << "record " << i;
  ASSERT_NEAR(a.z, b.z, 1e-9) << "record " << i;
}

fusion::Quaternion json_q(const json& j) {
  return {j["q"][0].get<double>(), j["q"][1].get<double>(), j["q"][2].get<double>(),
          j["q"][3].get<double>()};
}

client::Frame frame_of(const Message& m) {
  const auto f =
      client::decode_frame({reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()});
  EXPECT_TRUE(f);
  return f.value_or(client::Frame{});
}

TEST(DaemonEndToEnd, ReplayRecordsEqualQuatctlFuseInEveryFormatAndEncoding) {
  TempDir dir;
  const auto expected = fuse_reference(dir);
  ASSERT_GT(expected.size(), 8000u);
  const std::string sock = dir.file("q.sock");
  ChildProcess d(batch_replay(sock, 5), {}, dir.file("quatd.log"));
  Connection qj = watch(sock, R"({"cmd":"watch"})");
  Connection qb = watch(sock, R"({"cmd":"watch","encoding":"binary"})");
  Connection mj = watch(sock, R"({"cmd":"watch","format":"matrix","frame":"NED"})");
  Connection eb = watch(sock, R"({"cmd":"watch","format":"euler","encoding":"binary"})");
  Connection rj = watch(sock, R"({"cmd":"watch","format":"raw"})");
  recording::Reader log(kLog);
  const recording::ImuColumns cols(log.header(), kLog);
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto& q = expected[i];
    const json a = read_json(qj);
    ASSERT_EQ(a["class"], "ORIENTATION") << i;
    ASSERT_EQ(a["seq"].get<std::uint64_t>(), i);
    expect_quaternion_near(json_q(a), q, i);

    const Message bm = qb.read(kTimeoutMs);
    ASSERT_EQ(bm.kind, Message::Kind::kFrame) << i;
    const auto bf = frame_of(bm);
    ASSERT_EQ(bf.seq, i);
    expect_quaternion_near({bf.values[0], bf.values[1], bf.values[2], bf.values[3]}, q, i);

    const json m = read_json(mj);
    ASSERT_EQ(m["class"], "ORIENTATION") << i;  // not a timeout, before its keys are read
    ASSERT_EQ(m["seq"].get<std::uint64_t>(), i);
    const auto r = fusion::to_matrix(orientation_in(EarthFrame::kNed, q));
    for (int k = 0; k < 9; ++k)
      ASSERT_NEAR(m["R"][k].get<double>(), r.m[k / 3][k % 3], 1e-9) << i;

    const Message em = eb.read(kTimeoutMs);
    ASSERT_EQ(em.kind, Message::Kind::kFrame);
    const auto ef = frame_of(em);
    const auto e = fusion::to_euler(q);
    ASSERT_NEAR(ef.values[0], e.yaw, 1e-8) << i;
    ASSERT_NEAR(ef.values[1], e.pitch, 1e-8) << i;
    ASSERT_NEAR(ef.values[2], e.roll, 1e-8) << i;

    const json s = read_json(rj);
    const auto rec = cols.record(*log.next());
    ASSERT_EQ(s["class"], "SAMPLE") << i;
    ASSERT_EQ(s["g"], json::array({rec.gyro.x, rec.gyro.y, rec.gyro.z})) << i;
    ASSERT_EQ(s["a"], json::array({rec.accel.x, rec.accel.y, rec.accel.z})) << i;
  }
  // End of a replay that does not loop: clients drained, the stream ended in order (END),
  // connection closed, exit 0.
  expect_stream_end(qj, "source ended");
  EXPECT_EQ(d.wait(20), 0) << d.log();
  EXPECT_FALSE(std::filesystem::exists(sock));
}

TEST(DaemonEndToEnd, RateDecimationOnTheReplay) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  ChildProcess d(batch_replay(sock, 1), {}, dir.file("quatd.log"));
  Connection c = watch(sock, R"({"cmd":"watch","rate":10})");
  std::size_t n = 0;
  double last_t = -1;
  while (true) {
    const Message m = c.read_line(kTimeoutMs);
    if (m.kind != Message::Kind::kLine) break;
    const json j = json::parse(m.data);
    if (j["class"] == "END") break;
    const double t = j["t"].get<double>();
    if (last_t >= 0) {
      EXPECT_GT(t - last_t, 0.09);  // sample time, not wall time
    }
    last_t = t;
    ++n;
  }
  // 30 s of log at 10 Hz.
  EXPECT_GE(n, 298u);
  EXPECT_LE(n, 301u);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

TEST(DaemonEndToEnd, QuatctlRecordWritesTheSamplesOfTheLog) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  ChildProcess d(batch_replay(sock, 1), {}, dir.file("quatd.log"));
  testing::wait_for_socket(sock, 10);
  const std::string out = dir.file("rec.csv");
  const auto r = testing::run_process({QUATCTL_PATH, "record", out, "--socket", sock}, 60);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(d.wait(20), 0) << d.log();
  recording::Reader orig(kLog);
  recording::Reader rec(out);
  const recording::ImuColumns oc(orig.header(), kLog);
  const recording::ImuColumns rc(rec.header(), out);
  ASSERT_TRUE(rc.has_mag());
  // The drivers' events and the wall-clock instant follow the IMU columns.
  const auto& cols = rec.header().columns;
  ASSERT_EQ(cols.size(), 14u);
  EXPECT_EQ(std::vector<std::string>(cols.begin() + 10, cols.end()),
            (std::vector<std::string>{"saturated", "after_gap", "time_estimated", "utc"}));
  std::size_t n = 0;
  std::optional<double> offset, utc_offset;
  while (const auto* row = orig.next()) {
    const auto* row2 = rec.next();
    ASSERT_NE(row2, nullptr) << "recording ends early at row " << n;
    const auto a = oc.record(*row);
    const auto b = rc.record(*row2);
    EXPECT_EQ(a.gyro, b.gyro) << n;
    EXPECT_EQ(a.accel, b.accel) << n;
    EXPECT_EQ(a.mag, b.mag) << n;
    // Host time line: the log's times plus one constant offset.
    if (!offset) offset = b.t_s - a.t_s;
    EXPECT_NEAR(b.t_s - a.t_s, *offset, 1e-6) << n;
    // A replay's samples carry no driver events.
    for (std::size_t c = 10; c < 13; ++c)
      EXPECT_EQ(row2->text(c), "0") << n;
    // UTC = t + the wall clock's offset, which does not move during a replay of 30 s
    // (a step of the wall clock would be logged; none is expected here).
    const double utc = std::stod(std::string(row2->text(13)));
    EXPECT_GT(utc, 1.5e9) << n;  // after 2017: a wall-clock time, not a monotonic one
    if (!utc_offset) utc_offset = utc - b.t_s;
    EXPECT_NEAR(utc - b.t_s, *utc_offset, 1e-3) << n;
    ++n;
  }
  EXPECT_EQ(rec.next(), nullptr);
  EXPECT_GT(n, 8000u);
}

TEST(DaemonEndToEnd, QuatctlRecordStopsAfterCountAndDuration) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  ChildProcess d(quatd_args(sock, "replay:" + kLog + "?speed=0&loop=1",
                            {"--queue-records", "0", "--queue-bytes", "100000000"}),
                 {}, dir.file("quatd.log"));
  testing::wait_for_socket(sock, 10);
  auto rows = [](const std::string& path) {
    recording::Reader r(path);
    std::size_t n = 0;
    double first = 0, last = 0;
    while (const auto* row = r.next()) {
      if (n++ == 0) first = row->value(0);
      last = row->value(0);
    }
    return std::pair{n, last - first};
  };
  const auto a = testing::run_process(
      {QUATCTL_PATH, "record", dir.file("a.csv"), "--socket", sock, "--count", "500", "-q"}, 60);
  EXPECT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(rows(dir.file("a.csv")).first, 500u);
  const auto b = testing::run_process(
      {QUATCTL_PATH, "record", dir.file("b.csv"), "--socket", sock, "--duration", "2", "-q"}, 60);
  EXPECT_EQ(b.exit_code, 0) << b.err;
  const auto [n, span] = rows(dir.file("b.csv"));
  EXPECT_GT(n, 500u);
  EXPECT_LT(span, 2.0);
  EXPECT_GT(span, 1.9);  // 2 s of sample time at 285.7 Hz, less one sample period
  const auto bad = testing::run_process(
      {QUATCTL_PATH, "record", dir.file("c.csv"), "--socket", dir.file("none.sock")}, 30);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("none.sock"), std::string::npos) << bad.err;
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

TEST(DaemonEndToEnd, RecordToAFullDiskFailsClearlyAndTheDaemonGoesOn) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  ChildProcess d(batch_replay(sock, 2), {}, dir.file("quatd.log"));
  Connection other = watch(sock, R"({"cmd":"watch"})");
  const auto r = testing::run_process({QUATCTL_PATH, "record", "/dev/full", "--socket", sock}, 60);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  EXPECT_EQ(records_until_end(other), 8571);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

TEST(DaemonEndToEnd, ClientThatNeverReadsDoesNotHoldUpTheOthers) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  // 5 times real time (≈ 1.4 kHz, 6 s): the reading client would have to stall for about 3 s
  // to lose a record (so a loaded machine does not fail the test), while the stuck one, with a
  // 4000-record queue and a socket buffer of well under 4000 records, must drop some of 8571.
  ChildProcess d(quatd_args(sock, "replay:" + kLog + "?speed=5",
                            {"--wait-clients", "2", "--queue-records", "4000", "--queue-bytes", "0",
                             "--drain-timeout", "5"}),
                 {}, dir.file("quatd.log"));
  Connection stuck = watch(sock, R"({"cmd":"watch"})");
  Connection reader = watch(sock, R"({"cmd":"watch","encoding":"binary"})");
  std::uint64_t expected_seq = 0;
  for (; expected_seq < 8571; ++expected_seq) {
    const Message m = reader.read(kTimeoutMs);
    ASSERT_EQ(m.kind, Message::Kind::kFrame) << expected_seq;
    ASSERT_EQ(frame_of(m).seq, expected_seq);
  }
  const json all = json::parse(reader.request(R"({"cmd":"status"})", "STATUS", kTimeoutMs));
  EXPECT_EQ(all["dropped"], 0);
  EXPECT_GT(all["dropped_all_clients"].get<std::uint64_t>(), 0u);
  // The stuck client's own view: its newest records, and a dropped count that adds up.
  stuck.send_line(R"({"cmd":"status"})");
  std::vector<std::uint64_t> seqs;
  json st;
  for (;;) {
    const Message m = stuck.read_line(kTimeoutMs);
    ASSERT_EQ(m.kind, Message::Kind::kLine);
    const json j = json::parse(m.data);
    if (j["class"] == "STATUS") {
      st = j;
      break;
    }
    if (j["class"] == "END") continue;  // the replay ended while this client was not reading
    seqs.push_back(j["seq"].get<std::uint64_t>());
  }
  ASSERT_FALSE(seqs.empty());
  EXPECT_EQ(seqs.back(), 8570u);
  EXPECT_EQ(st["dropped"].get<std::uint64_t>(), 8571u - seqs.size());
  EXPECT_GT(st["dropped"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

TEST(DaemonEndToEnd, SigtermUnderLoadDrainsAndExitsZero) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  // An endless replay as fast as possible: the heaviest load the daemon can have.
  ChildProcess d(quatd_args(sock, "replay:" + kLog + "?speed=0&loop=1",
                            {"--wait-clients", "2", "--queue-records", "1000"}),
                 {}, dir.file("quatd.log"));
  Connection a = watch(sock, R"({"cmd":"watch","encoding":"binary"})");
  Connection b = watch(sock, R"({"cmd":"watch","format":"euler"})");  // never read
  for (int i = 0; i < 20000; ++i)
    ASSERT_EQ(a.read(kTimeoutMs).kind, Message::Kind::kFrame);
  d.signal(SIGTERM);
  // `a` keeps reading: the daemon ends the stream and closes the connection once it has
  // drained.
  Message m;
  do {
    m = a.read(kTimeoutMs);
  } while (m.kind == Message::Kind::kFrame);
  ASSERT_EQ(m.kind, Message::Kind::kLine);
  EXPECT_EQ(json::parse(m.data), (json{{"class", "END"}, {"reason", "SIGTERM"}}));
  EXPECT_EQ(a.read(kTimeoutMs).kind, Message::Kind::kClosed);
  EXPECT_EQ(d.wait(20), 0) << d.log();
  EXPECT_FALSE(std::filesystem::exists(sock));
  EXPECT_NE(d.log().find("SIGTERM"), std::string::npos);
}

TEST(DaemonEndToEnd, SighupReloadsOutputSettingsWithoutDroppingClients) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  const std::string cfg = dir.write("quatd.toml", "[output]\nframe = \"ENU\"\n");
  ChildProcess d(quatd_args(sock, "replay:" + kLog + "?speed=1&loop=1", {"--config", cfg}), {},
                 dir.file("quatd.log"));
  Connection c = watch(sock, R"({"cmd":"watch","rate":20})");
  ASSERT_EQ(read_json(c)["class"], "ORIENTATION");
  (void)dir.write("quatd.toml", "[output]\nframe = \"NED\"\n[filter]\ntau_acc_s = 2.0\n");
  d.signal(SIGHUP);
  // The same connection keeps streaming, and a new watch without a frame gets the new default.
  std::string frame;
  for (int i = 0; i < 200 && frame != "NED"; ++i) {
    const std::string w = c.request(R"({"cmd":"watch","rate":20})", "WATCH", kTimeoutMs);
    frame = json::parse(w)["frame"];
    if (frame != "NED") std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(frame, "NED");
  EXPECT_EQ(read_json(c)["class"], "ORIENTATION");
  // A broken file on reload keeps the running configuration.
  (void)dir.write("quatd.toml", "[output]\nframe = \"UP\"\n");
  d.signal(SIGHUP);
  c.send_line(R"({"cmd":"status"})");
  json s;
  do {
    s = read_json(c);
  } while (s["class"] == "ORIENTATION");
  EXPECT_EQ(s["class"], "STATUS");
  EXPECT_EQ(s["clients"], 1);
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
  EXPECT_NE(d.log().find("reloaded"), std::string::npos) << d.log();
  EXPECT_NE(d.log().find("output.frame"), std::string::npos) << d.log();
}

TEST(DaemonEndToEnd, TcpListenerServesTheStream) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  const std::string listen = "127.0.0.1:" + std::to_string(testing::free_tcp_port());
  ChildProcess d(batch_replay(sock, 1, {"--listen", listen}), {}, dir.file("quatd.log"));
  Connection c = connect_when_ready(listen, true);
  EXPECT_EQ(read_json(c)["class"], "VERSION");
  c.send_line(R"({"cmd":"watch","format":"euler"})");
  EXPECT_EQ(read_json(c)["class"], "WATCH");
  EXPECT_EQ(records_until_end(c), 8571);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

TEST(DaemonEndToEnd, SerialDeviceOnAPseudoTerminalStreamsThroughTheDaemon) {
  TempDir dir;
  ChildProcess device({QUATCTL_PATH, "serve-pty", kLog, "--protocol", "csv", "--loop"}, {},
                      dir.file("pty.log"));
  std::string pty;
  for (int i = 0; i < 1000 && pty.empty(); ++i) {
    const std::string out = device.log();
    if (const auto nl = out.find('\n'); nl != std::string::npos) pty = out.substr(0, nl);
    if (pty.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(pty.rfind("/dev/", 0), 0u) << device.log();
  const std::string sock = dir.file("q.sock");
  ChildProcess d(quatd_args(sock, "serial:" + pty + "?protocol=csv"), {}, dir.file("quatd.log"));
  Connection c = watch(sock, R"({"cmd":"watch","encoding":"binary"})");
  std::optional<std::uint64_t> last;
  for (int i = 0; i < 300; ++i) {
    const Message m = c.read(kTimeoutMs);
    ASSERT_EQ(m.kind, Message::Kind::kFrame) << d.log();
    const auto f = frame_of(m);
    if (last) {
      EXPECT_EQ(f.seq, *last + 1);
    }
    last = f.seq;
    const double n = std::sqrt(f.values[0] * f.values[0] + f.values[1] * f.values[1] +
                               f.values[2] * f.values[2] + f.values[3] * f.values[3]);
    EXPECT_NEAR(n, 1.0, 1e-9);
  }
  const json s = json::parse(c.request(R"({"cmd":"status"})", "STATUS", kTimeoutMs));
  EXPECT_EQ(s["source"]["state"], "streaming");
  EXPECT_NE(s["source"]["description"].get<std::string>().find("serial:"), std::string::npos);
  EXPECT_EQ(s["bad_frames"], 0);
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
  device.signal(SIGTERM);
  device.wait(10);
}

TEST(DaemonEndToEnd, SocketActivationUsesTheSocketFromSystemd) {
  const std::string activate = "/usr/bin/systemd-socket-activate";
  ASSERT_TRUE(std::filesystem::exists(activate)) << "package systemd provides " << activate;
  TempDir dir;
  const std::string sock = dir.file("activated.sock");
  const std::string unused = dir.file("own.sock");
  auto args = quatd_args(unused, "replay:" + kLog + "?speed=1&loop=1");
  args.insert(args.begin(), {activate, "-l", sock});
  ChildProcess d(args, {}, dir.file("quatd.log"));
  Connection c = connect_when_ready(sock);  // the first connection starts quatd
  EXPECT_EQ(read_json(c)["class"], "VERSION");
  c.send_line(R"({"cmd":"poll"})");
  json p;
  for (int i = 0; i < 200; ++i) {
    p = json::parse(c.request(R"({"cmd":"status"})", "STATUS", kTimeoutMs));
    if (p["samples"].get<std::uint64_t>() > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GT(p["samples"].get<std::uint64_t>(), 0u);
  EXPECT_FALSE(std::filesystem::exists(unused));  // it did not make a socket of its own
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
  EXPECT_NE(d.log().find("socket activation"), std::string::npos) << d.log();
}

/// A datagram socket standing in for systemd's notification socket.
class NotifyListener {
 public:
  explicit NotifyListener(std::string path) : path_(std::move(path)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strcpy(a.sun_path, path_.c_str());
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    timeval tv{0, 200'000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  }
  ~NotifyListener() { ::close(fd_); }
  /// Collects messages until one contains `needle` (bounded); true when found.
  bool wait_for(const std::string& needle, double timeout_s) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < until) {
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
      if (n > 0) all_ += std::string(buf, static_cast<std::size_t>(n)) + "\n";
      if (all_.find(needle) != std::string::npos) return true;
    }
    return false;
  }
  [[nodiscard]] const std::string& all() const { return all_; }

 private:
  std::string path_;
  int fd_ = -1;
  std::string all_;
};

TEST(DaemonEndToEnd, NotifiesReadyStatusAndWatchdogWhileSamplesFlow) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  NotifyListener notify(dir.file("notify.sock"));
  ChildProcess d(quatd_args(sock, "replay:" + kLog + "?speed=1"),
                 {{"NOTIFY_SOCKET", dir.file("notify.sock")}}, dir.file("quatd.log"), 200'000);
  EXPECT_TRUE(notify.wait_for("READY=1", 10)) << notify.all();
  EXPECT_TRUE(notify.wait_for("STATUS=streaming", 10)) << notify.all();
  EXPECT_TRUE(notify.wait_for("Hz, 0 clients", 10)) << notify.all();
  EXPECT_TRUE(notify.wait_for("WATCHDOG=1", 10)) << notify.all();
  d.signal(SIGTERM);
  EXPECT_TRUE(notify.wait_for("STOPPING=1", 10)) << notify.all();
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

TEST(DaemonEndToEnd, BadConfigurationExitsTwoNamingTheKey) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  const std::string cfg = dir.write("bad.toml", "[filter]\ntau_acc_s = -3\n");
  struct Case {
    std::vector<std::string> args;
    std::string in_message;
  };
  const std::vector<Case> cases = {
      {quatd_args(sock, "replay:" + kLog, {"--config", cfg}), "filter.tau_acc_s"},
      {quatd_args(sock, "nosuch:thing"), "unknown scheme 'nosuch'"},
      {quatd_args(sock, "replay:" + kLog + "?sped=0"), "sped"},
      {quatd_args(sock, "replay:" + kLog, {"--frame", "XYZ"}), "--frame"},
      {quatd_args(sock, "replay:" + kLog, {"--listen", "localhost"}), "socket.listen"},
      {{QUATD_PATH, "--socket", sock, "--allow-root"}, "source.uri"},
      {{QUATD_PATH, "--no-such-flag"}, "no-such-flag"},
      {quatd_args(sock, "replay:" + kLog, {"--socket-group", "quatd-no-such-group"}),
       "socket.group: no group named 'quatd-no-such-group'"},
  };
  for (const auto& c : cases) {
    const auto r = testing::run_process(c.args, 30);
    EXPECT_EQ(r.exit_code, 2) << c.in_message << ": " << r.err;
    EXPECT_NE((r.err + r.out).find(c.in_message), std::string::npos) << r.err;
    // Nothing of a daemon that did not start stays on disk.
    EXPECT_FALSE(std::filesystem::exists(sock)) << c.in_message;
  }
}

TEST(DaemonEndToEnd, RuntimeFailuresExitOne) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  // The log does not exist: a run-time failure, not a configuration error.
  const auto missing = testing::run_process(quatd_args(sock, "replay:/nonexistent.csv"), 30);
  EXPECT_EQ(missing.exit_code, 1) << missing.err;
  // Another daemon is already serving this socket.
  ChildProcess first(quatd_args(sock, "replay:" + kLog + "?speed=1&loop=1"), {},
                     dir.file("first.log"));
  Connection c = connect_when_ready(sock);
  const auto second = testing::run_process(quatd_args(sock, "replay:" + kLog), 30);
  EXPECT_EQ(second.exit_code, 1);
  EXPECT_NE(second.err.find("another quatd is listening"), std::string::npos) << second.err;
  EXPECT_EQ(read_json(c)["class"], "VERSION");  // the first one is unharmed
  first.signal(SIGINT);
  EXPECT_EQ(first.wait(20), 0) << first.log();
}

}  // namespace
}  // namespace quatd::daemon
