// SPDX-License-Identifier: MIT
// The daemon's loop and protocol through real sockets, with a scripted source on a thread.
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <sys/stat.h>
#include <cmath>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon_harness.hpp"
#include "json_lines.hpp"
#include "quatd/client/binary_frame.hpp"
#include "quatd/daemon/bias_store.hpp"
#include "quatd/daemon/frames.hpp"
#include "quatd/daemon/listeners.hpp"
#include "quatd/fusion/filter.hpp"
#include "quatd/sim/chips/fake_data_ready_line.hpp"

namespace quatd::daemon {
namespace {

using client::Connection;
using client::Message;
using nlohmann::json;
using testing::read_json;
using testing::RunningDaemon;
using testing::ScriptedSource;
using testing::TempDir;

constexpr int kTimeoutMs = 5000;

/// Connects, checks the greeting, sends `watch` and checks the WATCH answer.
Connection watcher(RunningDaemon& d, const std::string& watch) {
  Connection c = d.connect();
  const json v = read_json(c);
  EXPECT_EQ(v["class"], "VERSION");
  EXPECT_EQ(v["proto"], 1);
  EXPECT_EQ(v["release"], "9.8.7");
  c.send_line(watch);
  EXPECT_EQ(read_json(c)["class"], "WATCH");
  return c;
}

std::vector<fusion::Quaternion> expected_orientations(const std::vector<drivers::Sample>& in) {
  fusion::Filter f;
  std::vector<fusion::Quaternion> out;
  for (const auto& s : in) {
    f.update(s.imu());
    out.push_back(f.orientation());
  }
  return out;
}

std::unique_ptr<drivers::Source> scripted(const std::vector<drivers::Sample>& s, bool end = true,
                                          std::size_t batch = 256) {
  return std::make_unique<ScriptedSource>(s, batch, end);
}

TEST(DaemonLoop, StreamsEverySampleInOrderThenDrainsAndExits) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 1;
  const auto samples = testing::turning_samples(2000);
  const auto expected = expected_orientations(samples);
  RunningDaemon d(cfg, scripted(samples));
  Connection c = watcher(d, R"({"cmd":"watch"})");
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const json r = read_json(c);
    ASSERT_EQ(r["class"], "ORIENTATION") << i;
    ASSERT_EQ(r["seq"].get<std::uint64_t>(), i);
    EXPECT_DOUBLE_EQ(r["t"].get<double>(), static_cast<double>(samples[i].t_ns) * 1e-9);
    const auto& q = expected[i];
    EXPECT_EQ(r["q"], json::array({q.w, q.x, q.y, q.z}));
  }
  // The stream ends in order: END after the last record, then the connection closes.
  EXPECT_EQ(read_json(c), (json{{"class", "END"}, {"reason", "source ended"}}));
  EXPECT_EQ(c.read(kTimeoutMs).kind, Message::Kind::kClosed);
  EXPECT_EQ(d.wait(10), 0);
  EXPECT_NE(d.notifier().count_starting("READY=1"), 0u);
}

TEST(DaemonLoop, EveryFormatAndEncodingCarriesTheSameOrientation) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 5;
  const auto samples = testing::turning_samples(500);
  const auto expected = expected_orientations(samples);
  RunningDaemon d(cfg, scripted(samples));
  Connection qj = watcher(d, R"({"cmd":"watch","format":"quaternion","frame":"NED"})");
  Connection mb = watcher(d, R"({"cmd":"watch","format":"matrix","encoding":"binary"})");
  Connection ej = watcher(d, R"({"cmd":"watch","format":"euler","frame":"NWU"})");
  Connection rb = watcher(d, R"({"cmd":"watch","format":"raw","encoding":"binary"})");
  Connection rj = watcher(d, R"({"cmd":"watch","format":"raw"})");
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto q_ned = orientation_in(EarthFrame::kNed, expected[i]);
    const json a = read_json(qj);
    ASSERT_EQ(a["seq"].get<std::uint64_t>(), i);
    EXPECT_EQ(a["q"], json::array({q_ned.w, q_ned.x, q_ned.y, q_ned.z}));

    const Message m = mb.read(kTimeoutMs);
    ASSERT_EQ(m.kind, Message::Kind::kFrame);
    const auto f =
        client::decode_frame({reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()});
    ASSERT_TRUE(f);
    EXPECT_EQ(f->seq, i);
    EXPECT_EQ(f->t_ns, samples[i].t_ns);
    const auto r = fusion::to_matrix(expected[i]);
    for (int k = 0; k < 9; ++k)
      EXPECT_EQ(f->values[static_cast<std::size_t>(k)], r.m[k / 3][k % 3]);

    const json e = read_json(ej);
    const auto eu = fusion::to_euler(orientation_in(EarthFrame::kNwu, expected[i]));
    EXPECT_EQ(e["euler"], json::array({eu.yaw, eu.pitch, eu.roll}));

    const Message rm = rb.read(kTimeoutMs);
    ASSERT_EQ(rm.kind, Message::Kind::kFrame);
    const auto rf = client::decode_frame(
        {reinterpret_cast<const std::uint8_t*>(rm.data.data()), rm.data.size()});
    ASSERT_TRUE(rf);
    EXPECT_EQ(rf->values[2], samples[i].gyro.z);
    EXPECT_EQ(rf->values[8], samples[i].mag->z);

    const json s = read_json(rj);
    EXPECT_EQ(s["class"], "SAMPLE");
    EXPECT_EQ(s["a"], json::array({samples[i].accel.x, samples[i].accel.y, samples[i].accel.z}));
  }
  EXPECT_EQ(d.wait(10), 0);
}

TEST(DaemonLoop, ClientsChooseTheirBodyConventionAndTheConfigSetsTheDefault) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 3;
  cfg.default_body = BodyFrame::kFrd;
  const auto samples = testing::turning_samples(300);
  const auto expected = expected_orientations(samples);
  RunningDaemon d(cfg, scripted(samples));
  // Same earth frame, both conventions in one batch: the encodings must not be shared.
  Connection flu = watcher(d, R"({"cmd":"watch","frame":"NED","body":"FLU"})");
  Connection frd = watcher(d, R"({"cmd":"watch","frame":"NED","body":"FRD"})");
  Connection dflt = watcher(d, R"({"cmd":"watch","frame":"NED"})");
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto q_flu = orientation_in({EarthFrame::kNed, BodyFrame::kFlu}, expected[i]);
    const auto q_frd = orientation_in({EarthFrame::kNed, BodyFrame::kFrd}, expected[i]);
    const json a = read_json(flu);
    ASSERT_EQ(a["seq"].get<std::uint64_t>(), i);
    EXPECT_EQ(a["q"], json::array({q_flu.w, q_flu.x, q_flu.y, q_flu.z}));
    const json b = read_json(frd);
    EXPECT_EQ(b["q"], json::array({q_frd.w, q_frd.x, q_frd.y, q_frd.z}));
    EXPECT_EQ(read_json(dflt)["q"], b["q"]);
  }
  EXPECT_EQ(d.wait(10), 0);
}

TEST(DaemonLoop, RateDecimatesToAtMostTheRequestedRate) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 2;
  const auto samples = testing::turning_samples(3000, 1000.0);  // 3 s of sample time
  RunningDaemon d(cfg, scripted(samples));
  Connection slow = watcher(d, R"({"cmd":"watch","rate":50})");
  Connection all = watcher(d, R"({"cmd":"watch","rate":0})");
  // Read the full-rate client first: the daemon closes unread clients after its drain timeout.
  std::size_t n = 0;
  while (n < samples.size() && all.read_line(kTimeoutMs).kind == Message::Kind::kLine)
    ++n;
  EXPECT_EQ(n, samples.size());
  std::vector<std::uint64_t> seqs;
  for (;;) {
    const Message m = slow.read_line(kTimeoutMs);
    if (m.kind != Message::Kind::kLine) break;
    const json j = json::parse(m.data);
    if (j["class"] == "END") break;
    seqs.push_back(j["seq"].get<std::uint64_t>());
  }
  EXPECT_GE(seqs.size(), 149u);
  EXPECT_LE(seqs.size(), 151u);
  for (std::size_t i = 1; i < seqs.size(); ++i)
    EXPECT_EQ(seqs[i] - seqs[i - 1], 20u);  // 1000 Hz / 50 Hz
  EXPECT_EQ(d.wait(10), 0);
}

TEST(DaemonLoop, ClientThatNeverReadsLosesItsOldestRecordsOnly) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 2;
  cfg.queue.max_records = 100;
  cfg.queue.max_bytes = 0;
  const std::size_t n = 20000;
  // The source runs at most `ahead` samples ahead of the reading client, so that client can
  // never fall behind by more than its socket holds, however loaded the machine is.
  constexpr std::size_t ahead = 300;
  std::atomic<std::size_t> gate{ahead};
  RunningDaemon d(cfg,
                  std::make_unique<ScriptedSource>(testing::turning_samples(n), 100, true, &gate));
  Connection stuck = watcher(d, R"({"cmd":"watch"})");
  Connection fast = watcher(d, R"({"cmd":"watch","encoding":"binary"})");
  std::size_t got = 0;
  for (;;) {
    const Message m = fast.read(kTimeoutMs);
    if (m.kind != Message::Kind::kFrame) break;
    const auto f =
        client::decode_frame({reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()});
    ASSERT_EQ(f->seq, got);
    ++got;
    gate = got + ahead;
    if (got == n) break;
  }
  EXPECT_EQ(got, n);
  // Now the stuck client asks for its status and reads its whole backlog.
  stuck.send_line(R"({"cmd":"status"})");
  std::vector<std::uint64_t> seqs;
  json status;
  for (;;) {
    const Message m = stuck.read_line(kTimeoutMs);
    ASSERT_EQ(m.kind, Message::Kind::kLine);
    const json j = json::parse(m.data);
    if (j["class"] == "STATUS") {
      status = j;
      break;
    }
    if (j["class"] == "END") continue;  // the source ended while this client was not reading
    seqs.push_back(j["seq"].get<std::uint64_t>());
  }
  ASSERT_FALSE(seqs.empty());
  EXPECT_EQ(seqs.back(), n - 1);  // the newest record is never dropped
  EXPECT_LT(seqs.size(), n);
  for (std::size_t i = 1; i < seqs.size(); ++i)
    ASSERT_GT(seqs[i], seqs[i - 1]);
  EXPECT_EQ(status["dropped"].get<std::uint64_t>(), n - seqs.size());
  EXPECT_EQ(status["samples"].get<std::uint64_t>(), n);
  EXPECT_EQ(d.wait(10), 0);
}

TEST(DaemonLoop, BadCommandsGetAnErrorAndTheConnectionStaysOpen) {
  TempDir dir;
  RunningDaemon d(testing::test_config(dir), scripted(testing::turning_samples(10), false));
  Connection c = d.connect();
  EXPECT_EQ(read_json(c)["class"], "VERSION");
  for (const char* bad : {"nonsense", R"({"cmd":"launch"})", R"({"cmd":"watch","rate":"x"})",
                          "\xff\xfe{}", R"({"cmd":"poll","now":true})"}) {
    c.send_line(bad);
    const json e = read_json(c);
    EXPECT_EQ(e["class"], "ERROR") << bad;
    EXPECT_FALSE(e["message"].get<std::string>().empty());
  }
  c.send_line("");  // blank lines are ignored
  c.send_line(R"({"cmd":"status"})");
  const json s = read_json(c);
  EXPECT_EQ(s["class"], "STATUS");
  EXPECT_EQ(s["source"]["description"], "scripted test source");
  EXPECT_EQ(s["source"]["counters"]["bad_frames"], 3);
  EXPECT_EQ(s["bad_frames"], 3);
  EXPECT_EQ(s["clients"], 1);
  EXPECT_TRUE(s.contains("uptime_s"));
  EXPECT_TRUE(s.contains("rate_hz"));
  EXPECT_TRUE(s.contains("gyro_bias"));
  EXPECT_TRUE(s["filter"].contains("initializing"));
  c.send_line(R"({"cmd":"poll"})");
  const json p = read_json(c);
  EXPECT_EQ(p["class"], "ORIENTATION");
  EXPECT_EQ(p["seq"], 9);
  EXPECT_EQ(p["poll"], true);  // what tells it from a streamed record
  EXPECT_EQ(d.stop(), 0);
}

TEST(DaemonLoop, GetAnswersWithTheOrientationAtAnInstant) {
  TempDir dir;
  const auto samples = testing::turning_samples(200);
  const auto expected = expected_orientations(samples);
  RunningDaemon d(testing::test_config(dir), scripted(samples, false));
  Connection c = d.connect();
  EXPECT_EQ(read_json(c)["class"], "VERSION");
  // Wait until every sample has been through the pipeline.
  for (int i = 0; i < 200; ++i) {
    c.send_line(R"({"cmd":"poll"})");
    const json p = read_json(c);
    if (p.value("seq", 0) == 199) break;
  }
  const auto seconds = [&](std::size_t i) { return static_cast<double>(samples[i].t_ns) * 1e-9; };
  const auto q_of = [](const std::string& line) {
    const json j = json::parse(line);
    EXPECT_EQ(j["get"], true) << j;
    const auto& q = j["q"];
    return fusion::Quaternion{q[0], q[1], q[2], q[3]};
  };
  // At a sample: that sample's orientation.
  EXPECT_EQ(q_of(c.get_at(seconds(120), false, kTimeoutMs)), expected[120]);
  // Halfway between two samples: halfway along the arc that joins them.
  const double mid_t = 0.5 * (seconds(120) + seconds(121));
  const std::string mid_line = c.get_at(mid_t, false, kTimeoutMs);
  const auto mid = q_of(mid_line);
  const double whole = fusion::angle_between(expected[120], expected[121]);
  ASSERT_GT(whole, 1e-6);
  EXPECT_NEAR(fusion::angle_between(expected[120], mid), whole / 2, 1e-9);
  EXPECT_NEAR(fusion::angle_between(mid, expected[121]), whole / 2, 1e-9);
  EXPECT_NEAR(json::parse(mid_line)["t"].get<double>(), mid_t, 1e-9);
  // A little past the newest: propagated and flagged.
  const json ahead = json::parse(c.get_at(seconds(199) + 0.02, false, kTimeoutMs));
  const auto flags = ahead["flags"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(flags.begin(), flags.end(), "extrapolated"), flags.end()) << ahead;
  // Outside the history: the daemon's message, and the connection goes on.
  try {
    (void)c.get_at(seconds(0) - 1.0, false, kTimeoutMs);
    ADD_FAILURE() << "an instant before the history was answered";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("before the history"), std::string::npos) << e.what();
  }
  c.send_line(R"({"cmd":"watch","format":"raw"})");
  EXPECT_EQ(read_json(c)["class"], "WATCH");
  c.send_line(fmt::format(R"({{"cmd":"get","at":{}}})", seconds(100)));
  for (json j;;) {
    j = read_json(c);
    if (j["class"] == "SAMPLE") continue;
    EXPECT_EQ(j["class"], "ERROR");
    EXPECT_NE(j["message"].get<std::string>().find("raw format"), std::string::npos) << j;
    break;
  }
  EXPECT_EQ(d.stop(), 0);
}

TEST(DaemonLoop, ATriggerEdgePublishesTheOrientationAtItsInstant) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 2;
  const auto samples = testing::turning_samples(300);
  const auto expected = expected_orientations(samples);
  auto camera = std::make_unique<sim::FakeDataReadyLine>();
  sim::FakeDataReadyLine& strobe = *camera;
  std::vector<daemon::TriggerLine> lines;
  lines.push_back({"camera", std::move(camera)});
  RunningDaemon d(cfg, scripted(samples, false), std::nullopt, std::move(lines));
  Connection with = watcher(d, R"({"cmd":"watch","rate":1,"triggers":true})");
  Connection without = watcher(d, R"({"cmd":"watch","rate":1})");
  const auto next_trigger = [&](Connection& c) {
    for (;;) {
      const json j = read_json(c);
      if (j["class"] == "TRIGGER") return j;
      EXPECT_EQ(j["class"], "ORIENTATION") << j;
    }
  };
  // Wait until every sample has been through the pipeline, then fire between two samples.
  for (int i = 0; i < 500; ++i) {
    without.send_line(R"({"cmd":"poll"})");
    json p;
    do
      p = read_json(without);
    while (p.value("poll", false) != true && p["class"] != "ERROR");
    if (p.value("seq", 0) == 299) break;
  }
  const std::int64_t mid = (samples[150].t_ns + samples[151].t_ns) / 2;
  strobe.push_edge(mid);
  const json t = next_trigger(with);
  EXPECT_EQ(t["name"], "camera");
  EXPECT_EQ(t["seq"], 0);
  EXPECT_NEAR(t["t"].get<double>(), static_cast<double>(mid) * 1e-9, 1e-9);
  const auto& q = t["q"];
  const fusion::Quaternion got{q[0], q[1], q[2], q[3]};
  const double whole = fusion::angle_between(expected[150], expected[151]);
  EXPECT_NEAR(fusion::angle_between(expected[150], got), whole / 2, 1e-9);
  EXPECT_NEAR(fusion::angle_between(got, expected[151]), whole / 2, 1e-9);
  // An edge past the newest sample waits for a sample that never comes, then is propagated;
  // one far outside the history says why there is no orientation.
  strobe.push_edge(samples[299].t_ns + 20'000'000);
  const json ahead = next_trigger(with);
  EXPECT_EQ(ahead["seq"], 1);
  const auto flags = ahead["flags"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(flags.begin(), flags.end(), "extrapolated"), flags.end()) << ahead;
  strobe.push_edge(samples[0].t_ns - 5'000'000'000);
  const json lost = next_trigger(with);
  EXPECT_EQ(lost["seq"], 2);
  EXPECT_FALSE(lost.contains("q"));
  EXPECT_NE(lost["error"].get<std::string>().find("before the history"), std::string::npos) << lost;
  // The status counts the edges; a client that did not ask for triggers got none.
  without.send_line(R"({"cmd":"status"})");
  json s;
  do {
    s = read_json(without);
    EXPECT_NE(s["class"], "TRIGGER") << s;
  } while (s["class"] != "STATUS");
  EXPECT_EQ(s["triggers"]["camera"]["edges"], 3) << s["triggers"];
  EXPECT_EQ(s["triggers"]["camera"]["line"], "fake-drdy");
  EXPECT_EQ(d.stop(), 0);
}

TEST(DaemonLoop, HalfClosedClientStillGetsItsStream) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 1;
  RunningDaemon d(cfg, scripted(testing::turning_samples(1000)));
  Connection c = d.connect();
  // Like `echo '{"cmd":"watch"}' | nc -N -U quatd.sock`: send, then close the sending side.
  c.send_line(R"({"cmd":"watch"})");
  ::shutdown(c.fd(), SHUT_WR);
  EXPECT_EQ(read_json(c)["class"], "VERSION");
  EXPECT_EQ(read_json(c)["class"], "WATCH");
  std::size_t n = 0;
  json last;
  for (Message m; (m = c.read_line(kTimeoutMs)).kind == Message::Kind::kLine; ++n)
    last = json::parse(m.data);
  EXPECT_EQ(n, 1001u);  // every record, then the END of the stream
  EXPECT_EQ(last["class"], "END");
  EXPECT_EQ(d.wait(10), 0);
}

TEST(DaemonLoop, RandomBytesFromClientsNeverStopTheDaemon) {
  TempDir dir;
  RunningDaemon d(testing::test_config(dir), scripted(testing::turning_samples(100), false));
  std::uint32_t x = 12345;
  for (int k = 0; k < 20; ++k) {
    Connection c = d.connect();
    std::string junk;
    for (int i = 0; i < 3000; ++i) {
      x = x * 1664525u + 1013904223u;
      const auto b = static_cast<char>(x >> 24);
      junk.push_back(i % 97 == 0 ? '\n' : b);
    }
    c.send_raw(junk);
    // Drain whatever comes back (errors, or a close for a line over 4096 bytes).
    while (c.read(50).kind == Message::Kind::kLine) {
    }
  }
  Connection ok = d.connect();
  EXPECT_EQ(read_json(ok)["class"], "VERSION");
  ok.send_line(R"({"cmd":"status"})");
  EXPECT_EQ(read_json(ok)["class"], "STATUS");
  EXPECT_EQ(d.stop(), 0);
}

TEST(DaemonLoop, OverlongLineClosesOnlyThatConnection) {
  TempDir dir;
  RunningDaemon d(testing::test_config(dir), scripted(testing::turning_samples(10), false));
  Connection good = d.connect();
  Connection bad = d.connect();
  EXPECT_EQ(read_json(bad)["class"], "VERSION");
  bad.send_raw(std::string(5000, 'x'));
  EXPECT_EQ(bad.read(kTimeoutMs).kind, Message::Kind::kClosed);
  Connection bad2 = d.connect();
  EXPECT_EQ(read_json(bad2)["class"], "VERSION");
  bad2.send_line(R"({"cmd":"status","pad":")" + std::string(4100, 'p') + "\"}");
  EXPECT_EQ(bad2.read(kTimeoutMs).kind, Message::Kind::kClosed);
  EXPECT_EQ(read_json(good)["class"], "VERSION");
  good.send_line(R"({"cmd":"status"})");
  EXPECT_EQ(read_json(good)["class"], "STATUS");
  EXPECT_EQ(d.stop(), 0);
}

TEST(DaemonLoop, ALineOfExactlyTheLimitIsServedWithACrlfEnd) {
  TempDir dir;
  RunningDaemon d(testing::test_config(dir), scripted(testing::turning_samples(10), false));
  Connection c = d.connect();
  EXPECT_EQ(read_json(c)["class"], "VERSION");
  // {"cmd":"status"   …   } padded with blanks to exactly kMaxLineBytes, then "\r\n": the
  // '\r' is not part of the line, so the line is within the limit.
  const std::string head = R"({"cmd":"status")";
  const std::string line = head + std::string(kMaxLineBytes - head.size() - 1, ' ') + "}";
  ASSERT_EQ(line.size(), kMaxLineBytes);
  c.send_raw(line.substr(0, 4000));  // the end arrives later: an unfinished line of the limit
  c.send_raw(line.substr(4000) + "\r");
  c.send_raw("\n");
  EXPECT_EQ(read_json(c)["class"], "STATUS");
  // One byte more is over the limit, '\r' or not.
  c.send_raw(" " + line + "\r\n");
  EXPECT_EQ(c.read(kTimeoutMs).kind, Message::Kind::kClosed);
  EXPECT_EQ(d.stop(), 0);
}

TEST(DaemonLoop, ControlCommandsAreRefusedUnlessEnabledAndAllowed) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  {
    RunningDaemon d(cfg, scripted(testing::turning_samples(10), false));
    Connection c = d.connect();
    read_json(c);
    c.send_line(R"({"cmd":"reset"})");
    const json e = read_json(c);
    EXPECT_EQ(e["class"], "ERROR");
    EXPECT_NE(e["message"].get<std::string>().find("disabled"), std::string::npos);
  }
  cfg.control.enabled = true;
  cfg.control.uids = {::geteuid() + 1};
  {
    RunningDaemon d(cfg, scripted(testing::turning_samples(10), false));
    Connection c = d.connect();
    read_json(c);
    c.send_line(R"({"cmd":"tare"})");
    const json e = read_json(c);
    EXPECT_EQ(e["class"], "ERROR");
    EXPECT_NE(e["message"].get<std::string>().find("not in"), std::string::npos);
  }
  cfg.control.uids = {::geteuid()};
  {
    RunningDaemon d(cfg, scripted(testing::turning_samples(50), false));
    Connection c = d.connect();
    read_json(c);
    // Wait for the samples so that tare has an orientation to work on.
    for (int i = 0; i < 200; ++i) {
      c.send_line(R"({"cmd":"poll"})");
      if (read_json(c)["class"] == "ORIENTATION") break;
    }
    c.send_line(R"({"cmd":"tare"})");
    EXPECT_EQ(read_json(c), (json{{"class", "ACK"}, {"cmd", "tare"}}));
    c.send_line(R"({"cmd":"set_heading","deg":30,"frame":"NED"})");
    EXPECT_EQ(read_json(c)["class"], "ACK");
    c.send_line(R"({"cmd":"status"})");
    const json h = read_json(c)["heading"];
    EXPECT_EQ(h["tared"], true) << h;
    EXPECT_NE(h["offset_deg"].get<double>(), 0.0) << h;
    c.send_line(R"({"cmd":"reset"})");
    EXPECT_EQ(read_json(c)["class"], "ACK");
    c.send_line(R"({"cmd":"status"})");
    const json r = read_json(c)["heading"];
    EXPECT_EQ(r["tared"], false) << r;
    EXPECT_EQ(r["offset_deg"].get<double>(), 0.0) << r;
    c.send_line(R"({"cmd":"aid","speed":8})");
    EXPECT_EQ(read_json(c), (json{{"class", "ACK"}, {"cmd", "aid"}}));
  }
}

TEST(DaemonLoop, AidIsAControlCommandRefusedToAnUntrustedClient) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.control.enabled = true;
  cfg.control.uids = {::geteuid() + 1};  // not us
  RunningDaemon d(cfg, scripted(testing::turning_samples(10), false));
  Connection c = d.connect();
  read_json(c);
  c.send_line(R"({"cmd":"aid","speed":8})");
  const json e = read_json(c);
  EXPECT_EQ(e["class"], "ERROR");
  EXPECT_NE(e["message"].get<std::string>().find("not in"), std::string::npos);
  c.send_line(R"({"cmd":"status"})");
  const json st = read_json(c);
  ASSERT_EQ(st["class"], "STATUS");
  EXPECT_TRUE(st["filter"]["aid_speed"].is_null());
}

TEST(DaemonLoop, ControlOverTcpIsRefusedEvenWhenEnabled) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.control.enabled = true;
  cfg.control.uids = {::geteuid()};
  cfg.control.gids = {::getegid()};
  cfg.listen = "127.0.0.1:" + std::to_string(testing::free_tcp_port());
  RunningDaemon d(cfg, scripted(testing::turning_samples(10), false));
  Connection tcp = Connection::connect_tcp(cfg.listen);
  EXPECT_EQ(read_json(tcp)["class"], "VERSION");
  tcp.send_line(R"({"cmd":"reset"})");
  const json e = read_json(tcp);
  EXPECT_EQ(e["class"], "ERROR");
  EXPECT_NE(e["message"].get<std::string>().find("TCP"), std::string::npos);
  // The same command over the Unix socket from the same user is accepted.
  Connection unix_client = d.connect();
  read_json(unix_client);
  unix_client.send_line(R"({"cmd":"reset"})");
  EXPECT_EQ(read_json(unix_client)["class"], "ACK");
  // TCP clients get the stream like any other.
  tcp.send_line(R"({"cmd":"status"})");
  EXPECT_EQ(read_json(tcp)["class"], "STATUS");
}

TEST(DaemonLoop, QuietSourceMakesRecordsStaleAndStopsTheWatchdog) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.stale_after_s = 0.05;
  RunningDaemon d(cfg, scripted(testing::turning_samples(20), false), std::int64_t{20'000'000});
  Connection c = d.connect();
  read_json(c);
  json p;
  for (int i = 0; i < 400; ++i) {
    c.send_line(R"({"cmd":"poll"})");
    p = read_json(c);
    if (p["class"] == "ORIENTATION" &&
        std::find(p["flags"].begin(), p["flags"].end(), "stale") != p["flags"].end())
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_NE(std::find(p["flags"].begin(), p["flags"].end(), "stale"), p["flags"].end()) << p;
  c.send_line(R"({"cmd":"status"})");
  const json s = read_json(c);
  EXPECT_EQ(s["stale"], true);
  EXPECT_EQ(s["state"], "stale");
  const std::size_t pings = d.notifier().count_starting("WATCHDOG=1");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(d.notifier().count_starting("WATCHDOG=1"), pings);
  EXPECT_EQ(d.notifier().count_starting("READY=1"), 1u);
  EXPECT_EQ(d.stop(), 0);
}

/// A device read through a descriptor (an eventfd the test writes): one sample per write,
/// and every step asks to be called again `stall_ns` after the last data, as a serial port's
/// stall check does. Counts the steps that came with nothing to read at or after that deadline.
class EventFdSource final : public drivers::Source {
 public:
  explicit EventFdSource(std::int64_t stall_ns)
      : fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)), stall_ns_(stall_ns) {}
  ~EventFdSource() override { ::close(fd_); }
  EventFdSource(const EventFdSource&) = delete;
  EventFdSource& operator=(const EventFdSource&) = delete;
  [[nodiscard]] std::string describe() const override { return "eventfd test source"; }
  [[nodiscard]] int poll_fd() const noexcept override { return fd_; }
  std::optional<std::int64_t> step(std::int64_t now_ns,
                                   std::vector<drivers::Sample>& out) override {
    std::uint64_t n = 0;
    if (::read(fd_, &n, sizeof n) == static_cast<ssize_t>(sizeof n)) {
      for (std::uint64_t i = 0; i < n; ++i) {
        drivers::Sample smp = proto_;
        smp.t_ns = now_ns;
        out.push_back(smp);
      }
      delivered_ += n;
      last_data_ns_ = now_ns;
    } else if (last_data_ns_ != 0 && now_ns >= last_data_ns_ + stall_ns_) {
      ++stall_checks_;
    }
    return (last_data_ns_ != 0 ? last_data_ns_ : now_ns) + stall_ns_;
  }
  [[nodiscard]] drivers::SourceState state() const noexcept override {
    return drivers::SourceState::kStreaming;
  }
  [[nodiscard]] std::vector<drivers::Counter> counters() const override { return {}; }
  void write_one() const {
    const std::uint64_t one = 1;
    [[maybe_unused]] const auto w = ::write(fd_, &one, sizeof one);
  }
  [[nodiscard]] std::uint64_t delivered() const { return delivered_.load(); }
  [[nodiscard]] std::uint64_t stall_checks() const { return stall_checks_.load(); }

 private:
  int fd_;
  std::int64_t stall_ns_;
  drivers::Sample proto_ = testing::turning_samples(1).front();
  std::int64_t last_data_ns_ = 0;
  std::atomic<std::uint64_t> delivered_{0};
  std::atomic<std::uint64_t> stall_checks_{0};
};

TEST(DaemonLoop, AnFdSourceThatPushesItsDeadlineOnIsStillSteppedAtItWhenItGoesQuiet) {
  // Every sample moves the deadline later, and the timer is not re-armed for that: the armed
  // (earlier) expiry must come, step the source early, and arm the later deadline, so that the
  // stall check runs once the descriptor goes quiet.
  TempDir dir;
  auto src = std::make_unique<EventFdSource>(20'000'000);
  EventFdSource& dev = *src;
  RunningDaemon d(testing::test_config(dir), std::move(src));
  for (std::uint64_t i = 1; i <= 200; ++i) {
    dev.write_one();
    for (int w = 0; w < 5000 && dev.delivered() < i; ++w)
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    ASSERT_EQ(dev.delivered(), i) << "sample " << i << " was not read";
  }
  for (int w = 0; w < 500 && dev.stall_checks() == 0; ++w)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_GE(dev.stall_checks(), 1u) << "the quiet source was never stepped at its deadline";
  EXPECT_EQ(d.stop(), 0);
}

TEST(DaemonLoop, CoalescedRecordsAllGoOutInOrderAndTheLastWindowIsNotHeldBack) {
  // With a 20 ms window, samples that come one by one are held and go out together; when the
  // device goes quiet the window still ends (its timer), so the newest records reach the
  // client without waiting for another sample.
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.coalesce_us = 20000;
  auto src = std::make_unique<EventFdSource>(1'000'000'000);
  EventFdSource& dev = *src;
  RunningDaemon d(cfg, std::move(src));
  Connection c = watcher(d, R"({"cmd":"watch"})");
  constexpr std::uint64_t kCount = 30;
  for (std::uint64_t i = 1; i <= kCount; ++i) {
    dev.write_one();
    for (int w = 0; w < 5000 && dev.delivered() < i; ++w)
      std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  for (std::uint64_t i = 0; i < kCount; ++i) {
    const json r = read_json(c);
    ASSERT_EQ(r["class"], "ORIENTATION") << "record " << i << " was held back: " << r;
    ASSERT_EQ(r["seq"].get<std::uint64_t>(), i);
  }
  EXPECT_EQ(d.stop(), 0);
}

TEST(DaemonLoop, CoalescedRecordsAreSentBeforeTheStreamEnds) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.wait_clients = 1;
  cfg.coalesce_us = 20000;
  const auto samples = testing::turning_samples(500);
  RunningDaemon d(cfg, scripted(samples, true, 7));
  Connection c = watcher(d, R"({"cmd":"watch"})");
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const json r = read_json(c);
    ASSERT_EQ(r["class"], "ORIENTATION") << i << ": " << r;
    ASSERT_EQ(r["seq"].get<std::uint64_t>(), i);
  }
  EXPECT_EQ(read_json(c), (json{{"class", "END"}, {"reason", "source ended"}}));
  EXPECT_EQ(d.wait(10), 0);
}

TEST(DaemonLoop, RefusesToStartWhereAnotherDaemonListens) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  RunningDaemon first(cfg, scripted(testing::turning_samples(10), false));
  testing::RecordingNotifier n;
  drivers::MonotonicClock clock;
  DaemonParts parts;
  parts.config = cfg;
  parts.sources.push_back({"imu0", scripted(testing::turning_samples(10)), {}});
  parts.clock = &clock;
  parts.notifier = &n;
  parts.log = spdlog::null_logger_mt("second");
  parts.handle_signals = false;
  try {
    Daemon second(std::move(parts));
    FAIL() << "a second daemon started on the same socket";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("another quatd is listening"), std::string::npos);
  }
  // The first is unharmed.
  Connection c = first.connect();
  EXPECT_EQ(read_json(c)["class"], "VERSION");
}

TEST(DaemonLoop, StaleSocketFileIsReplacedAndDirectoryCreated) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.socket_path = dir.file("sub/dir/quatd.sock");
  std::filesystem::create_directories(dir.file("sub/dir"));
  {
    // A socket file nobody listens on, as a crashed daemon leaves it.
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strcpy(a.sun_path, cfg.socket_path.c_str());
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    ::close(fd);
  }
  cfg.socket_mode = 0600;
  RunningDaemon d(cfg, scripted(testing::turning_samples(10), false));
  Connection c = d.connect();
  EXPECT_EQ(read_json(c)["class"], "VERSION");
  struct stat st {};
  ASSERT_EQ(::stat(cfg.socket_path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600u);
  EXPECT_EQ(d.stop(), 0);
  EXPECT_FALSE(std::filesystem::exists(cfg.socket_path));  // removed at exit
}

TEST(DaemonLoop, GyroBiasIsLoadedWhenTrustedAndSavedAtStop) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.state_file = dir.file("bias.json");
  save_gyro_bias(cfg.state_file, {0.01, -0.02, 0.03});
  {
    RunningDaemon d(cfg, scripted({}, false));
    Connection c = d.connect();
    read_json(c);
    c.send_line(R"({"cmd":"status"})");
    EXPECT_EQ(read_json(c)["gyro_bias"], json::array({0.01, -0.02, 0.03}));
  }
  EXPECT_EQ(load_gyro_bias(cfg.state_file), (fusion::Vec3{0.01, -0.02, 0.03}));
  cfg.bias_policy = BiasPolicy::kRelearn;
  {
    RunningDaemon d(cfg, scripted({}, false));
    Connection c = d.connect();
    read_json(c);
    c.send_line(R"({"cmd":"status"})");
    EXPECT_EQ(read_json(c)["gyro_bias"], json::array({0.0, 0.0, 0.0}));
  }
  // Nothing was learnt (no sample, no rest): the bias of the earlier run is kept, not
  // replaced by an unsettled zero.
  EXPECT_EQ(load_gyro_bias(cfg.state_file), (fusion::Vec3{0.01, -0.02, 0.03}));
  // 8 s still at 200 Hz with a gyro offset: learnt at rest, and then saved.
  std::vector<drivers::Sample> still;
  for (int i = 0; i < 1600; ++i) {
    drivers::Sample s;
    s.t_ns = 1'000'000'000 + i * 5'000'000LL;
    s.gyro = {0.004, -0.003, 0.002};
    s.accel = {0.0, 0.0, 9.81};
    still.push_back(s);
  }
  {
    RunningDaemon d(cfg, scripted(still, true));
    EXPECT_EQ(d.wait(20), 0);
  }
  const auto learnt = load_gyro_bias(cfg.state_file);
  ASSERT_TRUE(learnt);
  EXPECT_NEAR(learnt->x, 0.004, 2e-4);
  EXPECT_NEAR(learnt->y, -0.003, 2e-4);
}

// A minute of tumbling at 200 Hz, the magnetometer with a hard iron `b` (µT).
std::vector<drivers::Sample> tumbling_with_hard_iron(const fusion::Vec3& b) {
  std::vector<drivers::Sample> v;
  fusion::Quaternion q;
  const fusion::Vec3 field{0.0, 19.0, -45.0};
  for (int i = 0; i < 12000; ++i) {
    const double t = static_cast<double>(i) * 0.005;
    const fusion::Vec3 w =
        i < 400 ? fusion::Vec3{}
                : 1.5 * fusion::Vec3{std::sin(0.7 * t), std::cos(0.5 * t), std::sin(0.3 * t + 1.0)};
    q = fusion::integrate(q, w, 0.005);
    drivers::Sample s;
    s.t_ns = 1'000'000'000 + i * 5'000'000LL;
    s.gyro = w;
    s.accel = fusion::rotate(fusion::conjugate(q), fusion::Vec3{0.0, 0.0, 9.81});
    s.mag = fusion::rotate(fusion::conjugate(q), field) + b;
    v.push_back(s);
  }
  return v;
}

TEST(DaemonLoop, TheOnlineCalibrationIsSavedBesideTheBiasAndLoadedOverTheSameFile) {
  TempDir dir;
  auto cfg = testing::test_config(dir);
  cfg.state_file = dir.file("state.json");
  cfg.filter.mag_calibration = true;
  const fusion::Vec3 hard_iron{15.0, -10.0, 20.0};
  {
    RunningDaemon d(cfg, scripted(tumbling_with_hard_iron(hard_iron), true));
    EXPECT_EQ(d.wait(60), 0);
  }
  const auto saved = load_mag_calibration(cfg.state_file);
  ASSERT_TRUE(saved);
  EXPECT_NEAR(saved->snapshot.params[5], hard_iron.x, 1.0);
  EXPECT_NEAR(saved->snapshot.params[6], hard_iron.y, 1.0);
  EXPECT_NEAR(saved->snapshot.params[7], hard_iron.z, 1.0);
  // Loaded at the next start (STATUS shows it in force) and, with nothing new learnt, saved
  // again as it was.
  {
    RunningDaemon d(cfg, scripted({}, false));
    Connection c = d.connect();
    read_json(c);
    c.send_line(R"({"cmd":"status"})");
    const json online = read_json(c)["online_calibration"];
    EXPECT_EQ(online["applied"], true) << online.dump();
    EXPECT_NEAR(online["hard_iron_uT"][0].get<double>(), hard_iron.x, 1.0) << online.dump();
    EXPECT_NEAR(online["hard_iron_uT"][2].get<double>(), hard_iron.z, 1.0) << online.dump();
    EXPECT_GT(online["hard_iron_sd_uT"].get<double>(), 0.0) << online.dump();
    EXPECT_EQ(d.stop(), 0);
  }
  EXPECT_EQ(load_mag_calibration(cfg.state_file), saved);
  // Over another file calibration it means nothing: ignored, and not carried on.
  cfg.sources[0].calibration.mag_hard_iron = {1.0, 0.0, 0.0};
  {
    RunningDaemon d(cfg, scripted({}, false));
    Connection c = d.connect();
    read_json(c);
    c.send_line(R"({"cmd":"status"})");
    EXPECT_EQ(read_json(c)["online_calibration"]["applied"], false);
    EXPECT_EQ(d.stop(), 0);
  }
  EXPECT_FALSE(load_mag_calibration(cfg.state_file));
}

}  // namespace
}  // namespace quatd::daemon
