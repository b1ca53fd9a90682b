// SPDX-License-Identifier: MIT
// The real quatd with two emulated chips (`sim:?...&chip=NAME`) as two named sources: faults
// scheduled on one (NAK burst, bus errors, a chip reset, FIFO overflow) never cost the other's
// client a record — its seq runs on without a gap —, quatctl and the C++ client choose a source
// by name, and bad source names exit 2 naming them. Every wait is bounded.
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../recording/temp_file.hpp"
#include "daemon_probe.hpp"
#include "daemon_process.hpp"
#include "e2e_client.hpp"
#include "quatd/client/connection.hpp"
#include "run_process.hpp"

namespace quatd::testing {
namespace {

using client::Connection;
using nlohmann::json;

long multi_counter(const json& status, std::size_t source, const char* name) {
  return status["sources"][source]["counters"].value(name, -1L);
}

/// Reads what `watcher` has been sent until the stream pauses for a millisecond; every
/// ORIENTATION record must name `source` and follow the previous one's seq by exactly one.
void expect_no_gap(Connection& watcher, const std::string& source, long& last_seq, long& records) {
  for (int i = 0; i < 100000; ++i) {
    const client::Message m = watcher.read_line(1);
    if (m.kind != client::Message::Kind::kLine) return;
    const json j = json::parse(m.data);
    if (j["class"] != "ORIENTATION") continue;
    ASSERT_EQ(j["source"], source) << m.data;
    const long seq = j["seq"].get<long>();
    if (last_seq >= 0) {
      ASSERT_EQ(seq, last_seq + 1) << "a gap in " << source << "'s stream";
    }
    last_seq = seq;
    ++records;
  }
}

TEST(DaemonMulti, FaultsOnOneEmulatedChipNeverGapTheOthersStream) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  const std::string healthy = "sim:?motion=rotation&rate=200&chip=mpu6500&drdy=1";
  const std::string faulty =
      "imu1=sim:?motion=rotation&rate=200&chip=icm42688p&drdy=1&check_ms=10&"
      "faults=nak@0.5,bus_error@1+0.3,reset@1.8,fifo_overflow@2.4";
  ChildProcess d(quatd_args(sock, healthy, {"--source", faulty}), child_env(),
                 dir.file("quatd.log"));
  Connection watcher = watch(sock, R"({"cmd":"watch","source":"imu0"})");
  Connection probe = connect_when_ready(sock);
  ASSERT_EQ(read_json(probe)["class"], "VERSION");

  long last_seq = -1, records = 0;
  json s;
  for (int i = 0; i < 500; ++i) {
    expect_no_gap(watcher, "imu0", last_seq, records);
    if (::testing::Test::HasFatalFailure()) return;
    s = status(probe);
    if (multi_counter(s, 1, "injected_fifo_overflow") >= 1 &&
        multi_counter(s, 1, "injected_reset") >= 1 && multi_counter(s, 1, "resets") >= 2 &&
        s["sources"][1]["state"] == "streaming")
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GE(multi_counter(s, 1, "injected_fifo_overflow"), 1) << s.dump() << "\n" << d.log();
  ASSERT_GE(multi_counter(s, 1, "resets"), 2) << s.dump();
  EXPECT_GE(multi_counter(s, 1, "bad_transfer"), 1) << s.dump();
  EXPECT_EQ(multi_counter(s, 0, "resets"), 0) << "the healthy chip saw none of it: " << s.dump();
  EXPECT_EQ(s["sources"][0]["state"], "streaming") << s.dump();
  EXPECT_EQ(s["sources"][1]["state"], "streaming") << s.dump();
  // The watcher had every imu0 record from its first to the one before this status.
  expect_no_gap(watcher, "imu0", last_seq, records);
  EXPECT_GT(records, 100) << "records seen while the faults ran";

  // quatctl and the C++ client choose by name.
  const auto out = run_process(
      {QUATCTL_PATH, "watch", "--socket", sock, "--source", "imu1", "--count", "3", "--json"}, 30);
  EXPECT_EQ(out.exit_code, 0) << out.err;
  EXPECT_NE(out.out.find(R"("source":"imu1")"), std::string::npos) << out.out;
  const auto bad = run_process({QUATCTL_PATH, "watch", "--socket", sock, "--source", "imu7"}, 30);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("unknown source 'imu7' (known: imu0, imu1)"), std::string::npos)
      << bad.err;
  Connection c = connect_when_ready(sock);
  ASSERT_EQ(read_json(c)["class"], "VERSION");
  client::WatchOptions w;
  w.source = "imu1";
  EXPECT_EQ(json::parse(c.watch(w, kE2eTimeoutMs))["source"], "imu1");

  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

TEST(DaemonMulti, BadSourceNamesExitTwoNamingThem) {
  TempDir dir;
  const auto twice =
      run_process(quatd_args(dir.file("a.sock"), "sim:", {"--source", "imu0=sim:"}), 30);
  EXPECT_EQ(twice.exit_code, 2) << twice.err;
  EXPECT_NE(twice.err.find("--source: the source name 'imu0' is given twice"), std::string::npos)
      << twice.err;
  const auto chars = run_process(quatd_args(dir.file("b.sock"), "left.front=sim:"), 30);
  EXPECT_EQ(chars.exit_code, 2) << chars.err;
  EXPECT_NE(chars.err.find("source name 'left.front' has characters not allowed"),
            std::string::npos)
      << chars.err;
  const auto bad_uri =
      run_process(quatd_args(dir.file("c.sock"), "sim:", {"--source", "imu1=nope:x"}), 30);
  EXPECT_EQ(bad_uri.exit_code, 2) << bad_uri.err;
  EXPECT_NE(bad_uri.err.find("quatd: source.uri (imu1): "), std::string::npos) << bad_uri.err;
}

// Two emulated chips on one body, one of which develops a fault, behind a redundant output:
// the faulty chip is left out, the output fails over to the other without a jump, and its
// watcher is told; for each fault of docs/simulation.md "Sensor faults".
class DaemonRedundant : public ::testing::TestWithParam<const char*> {};

TEST_P(DaemonRedundant, AFaultyChipIsLeftOutAndTheOutputFailsOverWithoutAJump) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  const std::string chip = "sim:?motion=sine&rate=200&chip=mpu6500&drdy=1&noise=default";
  ChildProcess d(quatd_args(sock, "a=" + chip + "&seed=3&" + GetParam(),
                            {"--source", "b=" + chip + "&seed=4", "--redundant", "body=a,b"}),
                 child_env(), dir.file("quatd.log"));
  Connection watcher = watch(sock, R"({"cmd":"watch","source":"body"})");
  std::vector<json> records, events;
  // Until one second of records after the failover (bounded: 40 s of stream at most).
  std::size_t after_failover = 0;
  for (int i = 0; i < 8000 && after_failover < 200; ++i) {
    const json j = read_json(watcher);
    ASSERT_NE(j["class"], "NOTHING") << d.log();
    if (j["class"] == "REDUNDANCY") {
      events.push_back(j);
    } else if (j["class"] == "ORIENTATION") {
      ASSERT_EQ(j["source"], "body");
      records.push_back(j);
      if (!events.empty() && events.back()["event"] == "failover") ++after_failover;
    }
  }
  ASSERT_EQ(after_failover, 200u) << d.log();
  const auto excluded = std::find_if(events.begin(), events.end(),
                                     [](const json& e) { return e["event"] == "excluded"; });
  ASSERT_NE(excluded, events.end());
  EXPECT_EQ((*excluded)["member"], "a") << excluded->dump();
  EXPECT_EQ(events.back()["event"], "failover");
  EXPECT_EQ(events.back()["from"], "a");
  EXPECT_EQ(events.back()["member"], "b");
  // The sine turns the body at most about 60 °/s: under 0.5° between records 5 ms apart, at
  // the failover too.
  // The angle between two records' orientations: 2 acos |q1 · q2|.
  const auto angle = [](const json& a, const json& b) {
    double dot = 0.0;
    for (std::size_t i = 0; i < 4; ++i)
      dot += a["q"][i].get<double>() * b["q"][i].get<double>();
    return 2.0 * std::acos(std::min(1.0, std::abs(dot)));
  };
  double worst = 0.0;
  for (std::size_t k = 1; k < records.size(); ++k) {
    ASSERT_EQ(records[k]["seq"].get<long>(), records[k - 1]["seq"].get<long>() + 1);
    ASSERT_GT(records[k]["t"].get<double>(), records[k - 1]["t"].get<double>());
    worst = std::max(worst, angle(records[k - 1], records[k]));
  }
  EXPECT_LT(worst * 180.0 / std::numbers::pi, 0.5);
  Connection probe = connect_when_ready(sock);
  ASSERT_EQ(read_json(probe)["class"], "VERSION");
  const json st = status(probe)["redundant"];
  EXPECT_EQ(st["in_use"], "b") << st.dump();
  EXPECT_EQ(st["members"][0]["state"], "out") << st.dump();
  EXPECT_EQ(st["failovers"], 1) << st.dump();
  ::kill(d.pid(), SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

INSTANTIATE_TEST_SUITE_P(Faults, DaemonRedundant,
                         ::testing::Values("gyro_bias_step=0.05,0,0&gyro_bias_step_s=3",
                                           "gyro_stuck=y&gyro_stuck_s=3", "dropout_s=3,4"));

TEST(DaemonRedundant, QuatctlWatchSaysWhatHappensToTheOutputOnStderr) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  // Generated samples without a chip, so that the dropout is a real gap in a's stream (an
  // emulated chip goes on converting and repeats its reading: docs/simulation.md).
  const std::string sim = "sim:?motion=sine&rate=200&noise=default";
  // The sources start with the watch, so the dropout 1 s later falls inside it.
  ChildProcess d(quatd_args(sock, "a=" + sim + "&seed=3&dropout_s=1,2",
                            {"--source", "b=" + sim + "&seed=4", "--redundant", "body=a,b",
                             "--wait-clients", "1"}),
                 child_env(), dir.file("quatd.log"));
  (void)connect_when_ready(sock);
  const auto w = run_process(
      {QUATCTL_PATH, "watch", "--socket", sock, "--source", "body", "--json", "--count", "600"},
      60);
  EXPECT_EQ(w.exit_code, 0) << w.err;
  EXPECT_NE(w.err.find("quatctl: redundant body: a excluded (no sample for"), std::string::npos)
      << w.err;
  EXPECT_NE(w.err.find("quatctl: redundant body: failover from a to b"), std::string::npos)
      << w.err;
  // stdout holds the records only.
  EXPECT_EQ(std::count(w.out.begin(), w.out.end(), '\n'), 600);
  EXPECT_EQ(w.out.find("REDUNDANCY"), std::string::npos);
  ::kill(d.pid(), SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

TEST(DaemonRedundant, BadRedundantOutputsExitTwoNamingThem) {
  TempDir dir;
  const auto clash = run_process(
      quatd_args(dir.file("a.sock"), "a=sim:", {"--source", "b=sim:", "--redundant", "a=a,b"}), 30);
  EXPECT_EQ(clash.exit_code, 2) << clash.err;
  EXPECT_NE(clash.err.find("'a' is already a source's name"), std::string::npos) << clash.err;
  const auto unknown = run_process(
      quatd_args(dir.file("b.sock"), "a=sim:", {"--source", "b=sim:", "--redundant", "r=a,c"}), 30);
  EXPECT_EQ(unknown.exit_code, 2) << unknown.err;
  EXPECT_NE(unknown.err.find("'c' is not a source"), std::string::npos) << unknown.err;
  const auto one = run_process(
      quatd_args(dir.file("c.sock"), "a=sim:", {"--source", "b=sim:", "--redundant", "r=a"}), 30);
  EXPECT_EQ(one.exit_code, 2) << one.err;
  EXPECT_NE(one.err.find("needs at least two"), std::string::npos) << one.err;
}

}  // namespace
}  // namespace quatd::testing
