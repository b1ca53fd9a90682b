// SPDX-License-Identifier: MIT
// quatctl watch, get and status through the real binaries: a live quatd replays the bundled
// BROAD excerpt, quatctl talks to it. Every wait is bounded; nothing asserts on timing.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../daemon/daemon_process.hpp"
#include "cli.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    out.push_back(l);
  return out;
}

std::vector<std::string> fields_of(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string f; in >> f;)
    out.push_back(f);
  return out;
}

/// A quatd replaying the excerpt on a socket in a temporary directory. At speed 0 it waits
/// for one watching client and keeps every record for it (queues as large as the log).
class LiveDaemon {
 public:
  explicit LiveDaemon(const std::string& speed, std::vector<std::string> extra = {})
      : socket_(dir_.file("q.sock")),
        daemon_(args(speed, std::move(extra)), {}, dir_.file("quatd.log")) {
    wait_for_socket(socket_, 10);
  }
  [[nodiscard]] const std::string& socket() const { return socket_; }
  ChildProcess& process() { return daemon_; }
  TempDir& dir() { return dir_; }

 private:
  std::vector<std::string> args(const std::string& speed, std::vector<std::string> extra) const {
    std::vector<std::string> a = {QUATD_PATH, "--source", "replay:" + kExcerpt + "?speed=" + speed,
                                  "--socket", socket_,    "--log-target",
                                  "stderr"};
    if (speed == "0")
      a.insert(a.end(),
               {"--wait-clients", "1", "--queue-records", "0", "--queue-bytes", "100000000"});
    if (::geteuid() == 0) a.push_back("--allow-root");
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  TempDir dir_;
  std::string socket_;
  ChildProcess daemon_;
};

std::vector<std::array<double, 4>> fused_quaternions(const TempDir& dir) {
  const std::string out = dir.file("fused.csv");
  const auto r = quatctl({"fuse", kExcerpt, "-o", out, "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  recording::ReaderOptions opts;
  opts.require_imu_columns = false;
  recording::Reader reader(out, opts);
  std::vector<std::array<double, 4>> q;
  while (const auto* row = reader.next())
    q.push_back({row->value(1), row->value(2), row->value(3), row->value(4)});
  return q;
}

TEST(QuatctlWatch, JsonPrintsTheRequestedNumberOfRecordsOnePerLine) {
  LiveDaemon d("0");
  const auto r = quatctl({"watch", "--socket", d.socket(), "--json", "--count", "50"}, 60);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 50u);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const json j = json::parse(lines[i]);
    EXPECT_EQ(j["class"], "ORIENTATION");
    EXPECT_EQ(j["seq"].get<std::uint64_t>(), i);
    ASSERT_EQ(j["q"].size(), 4u);
    double n2 = 0;
    for (const auto& v : j["q"])
      n2 += v.get<double>() * v.get<double>();
    EXPECT_NEAR(n2, 1.0, 1e-9);
  }
}

TEST(QuatctlWatch, StateFlagsChangeOnceOnTheReplayWhileEventsFlicker) {
  LiveDaemon d("0");
  const auto r = quatctl(
      {"watch", "--socket", d.socket(), "--json", "--extras", "rate,lin_acc,lin_acc_earth,utc"},
      120);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 8571u);
  std::map<std::string, int> changes;
  std::set<std::string> prev;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const json j = json::parse(lines[i]);
    std::set<std::string> now;
    for (const auto& f : j["flags"])
      now.insert(f.get<std::string>());
    if (i > 0)
      for (const auto* set : {&now, &prev})
        for (const auto& f : *set)
          if (now.count(f) != prev.count(f)) ++changes[f];
    prev = now;
    ASSERT_EQ(j["rate"].size(), 3u);
    ASSERT_EQ(j["lin_acc"].size(), 3u);
    ASSERT_EQ(j["lin_acc_earth"].size(), 3u);
    ASSERT_TRUE(j["utc"].is_number());
  }
  // Each state flag changes once, at the end of the start-up (docs/protocol.md "flags"),
  // while the per-window verdicts come and go with the motion.
  EXPECT_EQ(changes["attitude_valid"], 1);
  EXPECT_EQ(changes["heading_valid"], 1);
  EXPECT_EQ(changes["heading_initializing"], 1);
  EXPECT_EQ(changes["mag_disturbed"], 0);
  EXPECT_EQ(changes["mode_6d"], 0);
  EXPECT_GT(changes["mag_rejected"], 100);
  EXPECT_GT(changes["accel_rejected"], 100);
  EXPECT_TRUE(prev.count("attitude_valid") && prev.count("heading_valid"));
}

TEST(QuatctlWatch, ExtrasAreColumnsAndAnUnknownOneIsAUsageError) {
  LiveDaemon d("0");
  const auto r = quatctl({"watch", "--socket", d.socket(), "--count", "3", "--extras", "rate"}, 60);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(fields_of(lines[0]), (std::vector<std::string>{"seq", "t_s", "w", "x", "y", "z",
                                                           "wx_rps", "wy_rps", "wz_rps", "flags"}));
  EXPECT_EQ(fields_of(lines[1]).size(), 10u);
  TempDir dir;
  const auto bad =
      quatctl({"watch", "--socket", dir.file("none.sock"), "--extras", "rate,covariance"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--extras: unknown extra 'covariance'"));
}

TEST(QuatctlWatch, ReadableColumnsMatchQuatctlFuseOnTheSameLog) {
  LiveDaemon d("0");
  const auto expected = fused_quaternions(d.dir());
  ASSERT_GT(expected.size(), 200u);
  const auto r = quatctl({"watch", "--socket", d.socket(), "--count", "200"}, 60);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 201u);
  EXPECT_EQ(fields_of(lines[0]),
            (std::vector<std::string>{"seq", "t_s", "w", "x", "y", "z", "flags"}));
  // The flags column starts where the header says, on every line.
  const auto flags_at = lines[0].find("flags");
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = fields_of(lines[i]);
    ASSERT_EQ(f.size(), 7u) << lines[i];
    EXPECT_EQ(std::stoul(f[0]), i - 1);
    EXPECT_EQ(lines[i].find_first_not_of(' ', flags_at - 1), flags_at) << lines[i];
    for (std::size_t k = 0; k < 4; ++k)  // printed with 5 decimals
      EXPECT_NEAR(std::stod(f[2 + k]), expected[i - 1][k], 6e-6) << lines[i];
  }
  // The filter starts from the first sample: it says so.
  EXPECT_THAT(fields_of(lines[1])[6], HasSubstr("initializing"));
}

TEST(QuatctlWatch, EulerInDegreesStaysInTheAngleRanges) {
  LiveDaemon d("0");
  const auto r = quatctl({"watch", "--socket", d.socket(), "--format", "euler", "--deg", "--frame",
                          "ned", "--count", "300"},
                         60);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 301u);
  EXPECT_EQ(fields_of(lines[0]),
            (std::vector<std::string>{"seq", "t_s", "yaw_deg", "pitch_deg", "roll_deg", "flags"}));
  bool beyond_a_radian = false;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = fields_of(lines[i]);
    ASSERT_EQ(f.size(), 6u);
    const double yaw = std::stod(f[2]), pitch = std::stod(f[3]), roll = std::stod(f[4]);
    EXPECT_LE(std::abs(yaw), 180.0);
    EXPECT_LE(std::abs(pitch), 90.0);
    EXPECT_LE(std::abs(roll), 180.0);
    beyond_a_radian |= std::abs(yaw) > 3.2 || std::abs(roll) > 3.2;
  }
  // Radians would never leave [-pi, pi]: the values really are degrees.
  EXPECT_TRUE(beyond_a_radian);
}

TEST(QuatctlWatch, RateAndTheEndOfTheReplayEndTheWatchWithStatusZero) {
  LiveDaemon d("0");
  const auto r = quatctl({"watch", "--socket", d.socket(), "--json", "--rate", "10"}, 60);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 30 s of sample time at 10 Hz.
  const auto n = lines_of(r.out).size();
  EXPECT_GE(n, 298u);
  EXPECT_LE(n, 301u);
  EXPECT_EQ(d.process().wait(20), 0);
}

TEST(QuatctlWatch, CountNotReachedBeforeTheStreamEndsIsAnError) {
  LiveDaemon d("0");
  const auto r =
      quatctl({"watch", "--socket", d.socket(), "--json", "--rate", "1", "--count", "1000"}, 60);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("quatd ended the stream (source ended) after"));
  EXPECT_THAT(r.err, HasSubstr("of 1000 records"));
}

/// The argv of quatctl watch --json on `d`, run in the background by the caller.
std::vector<std::string> watch_args(const LiveDaemon& d) {
  return {QUATCTL_PATH, "watch", "--socket", d.socket(), "--json"};
}

/// Waits (bounded) until the background watch has printed its first record.
void wait_for_first_record(const ChildProcess& watch) {
  for (int i = 0; i < 1000 && watch.log().find("ORIENTATION") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_THAT(watch.log(), HasSubstr("ORIENTATION"));
}

TEST(QuatctlWatch, ADaemonThatDiesEndsTheWatchWithStatusThree) {
  LiveDaemon d("1");
  ChildProcess watch(watch_args(d), {}, d.dir().file("watch.out"));
  wait_for_first_record(watch);
  d.process().signal(SIGKILL);
  EXPECT_EQ(watch.wait(20), 3) << watch.log();
  EXPECT_THAT(watch.log(), HasSubstr("closed the connection without ending the stream"));
}

TEST(QuatctlWatch, ADaemonStoppedBySigtermEndsTheWatchWithStatusZero) {
  LiveDaemon d("1");
  ChildProcess watch(watch_args(d), {}, d.dir().file("watch.out"));
  wait_for_first_record(watch);
  d.process().signal(SIGTERM);
  EXPECT_EQ(watch.wait(20), 0) << watch.log();
  EXPECT_EQ(d.process().wait(20), 0);
}

TEST(QuatctlClient, MissingSocketNamesThePathAndTheLikelyCause) {
  TempDir dir;
  const std::string sock = dir.file("none.sock");
  for (const char* cmd : {"watch", "get", "status", "record"}) {
    std::vector<std::string> args = {cmd, "--socket", sock};
    if (std::string(cmd) == "record") args.insert(args.begin() + 1, dir.file("out.csv"));
    const auto r = quatctl(args, 30);
    EXPECT_EQ(r.exit_code, 1) << cmd;
    EXPECT_THAT(r.err, HasSubstr("cannot connect to " + sock + ": No such file or directory"))
        << cmd;
    EXPECT_THAT(r.err, HasSubstr("is quatd running? (--socket PATH)")) << cmd;
  }
}

TEST(QuatctlClient, BadOptionsAreUsageErrorsNamingTheOption) {
  TempDir dir;
  const std::string sock = dir.file("none.sock");
  auto r = quatctl({"watch", "--socket", sock, "--format", "quat"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--format: unknown format 'quat'"));
  r = quatctl({"get", "--socket", sock, "--frame", "XYZ"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--frame: unknown frame 'XYZ'"));
  r = quatctl({"watch", "--socket", sock, "--tcp", "127.0.0.1:4747"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("excludes"));
  r = quatctl({"status", "--tcp", "localhost"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("expected HOST:PORT"));
  r = quatctl({"watch", "--socket", sock, "--rate", "-1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--rate"));
}

TEST(QuatctlClient, GetAndStatusReadableAndJsonOnALiveReplay) {
  LiveDaemon d("1");
  // The replay runs in real time: wait (bounded) for the first sample.
  ProcessResult g;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  do {
    g = quatctl({"get", "--socket", d.socket(), "--json"}, 30);
    if (g.exit_code == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  } while (std::chrono::steady_clock::now() < until);
  ASSERT_EQ(g.exit_code, 0) << g.err;
  const json j = json::parse(g.out);
  EXPECT_EQ(j["class"], "ORIENTATION");
  EXPECT_EQ(j["q"].size(), 4u);

  auto r = quatctl({"get", "--socket", d.socket(), "--format", "matrix", "--frame", "NED"}, 30);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 2u) << r.out;
  EXPECT_EQ(fields_of(lines[0]).size(), 12u);  // seq, t, 9 entries, flags
  const auto m = fields_of(lines[1]);
  ASSERT_EQ(m.size(), 12u);
  for (int row = 0; row < 3; ++row) {  // a rotation: unit rows
    double n2 = 0;
    for (int c = 0; c < 3; ++c)
      n2 += std::pow(std::stod(m[2 + 3 * row + c]), 2);
    EXPECT_NEAR(n2, 1.0, 1e-3);
  }

  r = quatctl({"get", "--socket", d.socket(), "--format", "raw", "--json"}, 30);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["class"], "SAMPLE");

  r = quatctl({"status", "--socket", d.socket(), "--json"}, 30);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = json::parse(r.out);
  EXPECT_EQ(s["class"], "STATUS");
  EXPECT_EQ(s["events"]["saturated_samples"], 0);
  EXPECT_EQ(s["time"]["clock"], "monotonic");
  EXPECT_GT(s["latency"]["samples"].get<int>(), 0);
  EXPECT_LE(s["latency"]["p50_us"].get<double>(), s["latency"]["p99_us"].get<double>());
  EXPECT_LE(s["latency"]["p99_us"].get<double>(), s["latency"]["max_us"].get<double>());

  r = quatctl({"status", "--socket", d.socket()}, 30);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("source    replay:" + kExcerpt));
  EXPECT_THAT(r.out, HasSubstr("1 connected"));  // this client
  EXPECT_THAT(r.out, HasSubstr("gyro bias"));
  EXPECT_THAT(r.out, HasSubstr("events    0 saturated, 0 after a gap, 0 time estimated"));
  EXPECT_THAT(r.out, HasSubstr("latency   p50 "));
  EXPECT_THAT(r.out, HasSubstr("time      t on the monotonic clock; 0 wall-clock steps"));
  d.process().signal(SIGTERM);
  EXPECT_EQ(d.process().wait(20), 0);
}

/// A loopback port that was free a moment ago (the kernel's choice for port 0).
int free_tcp_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(a);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0)
    ADD_FAILURE() << "no free loopback port";
  ::close(fd);
  return ntohs(a.sin_port);
}

/// Waits (at most 10 s) until something accepts on loopback `port`: quatd opens its TCP
/// listener after its Unix socket, so the socket being there does not mean the port is.
bool tcp_port_accepts(int port) {
  for (int i = 0; i < 1000; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    const bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0;
    ::close(fd);
    if (ok) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

TEST(QuatctlClient, WatchOverTcpGetsTheSameStream) {
  const int port = free_tcp_port();
  const std::string tcp = "127.0.0.1:" + std::to_string(port);
  LiveDaemon d("0", {"--listen", tcp});
  ASSERT_TRUE(tcp_port_accepts(port)) << d.process().log();
  const auto r = quatctl({"watch", "--tcp", tcp, "--json", "--count", "5"}, 60);
  ASSERT_EQ(r.exit_code, 0) << r.err << d.process().log();
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 5u);
  for (std::size_t i = 0; i < lines.size(); ++i)
    EXPECT_EQ(json::parse(lines[i])["seq"].get<std::uint64_t>(), i);
}

TEST(QuatctlHelp, EverySubcommandDescribesItsOptions) {
  const std::map<std::string, std::vector<std::string>> options = {
      {"watch",
       {"--format", "--rate", "--count", "--frame", "--deg", "--json", "--socket", "--tcp",
        "--timeout"}},
      {"get", {"--format", "--frame", "--deg", "--json", "--socket", "--tcp"}},
      {"status", {"--json", "--socket", "--tcp"}},
      {"record", {"--count", "--duration", "--socket", "--tcp"}},
      {"fuse", {}},
      {"eval", {}},
      {"plot", {}},
      {"simulate", {}},
      {"serve-pty", {}},
      {"read-serial", {}}};
  for (const auto& [cmd, opts] : options) {
    const auto r = quatctl({cmd, "--help"});
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_THAT(r.out, HasSubstr("Usage:")) << cmd;
    for (const auto& o : opts)
      EXPECT_THAT(r.out, HasSubstr(o)) << cmd;
  }
}

}  // namespace
}  // namespace quatd::testing
