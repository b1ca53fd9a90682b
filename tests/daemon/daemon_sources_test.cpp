// SPDX-License-Identifier: MIT
// Several sources in one Daemon (docs/drivers.md "Several IMUs"): each is streamed apart and
// named in its records, clients choose by name, status reports each, a source that fails is
// restarted while the others stream without a gap, and the daemon exits 1 once every source has
// failed for good. Every wait is bounded; no pass/fail depends on a duration.
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon_harness.hpp"
#include "json_lines.hpp"

namespace quatd::daemon {
namespace {

using client::Connection;
using client::Message;
using nlohmann::json;
using testing::read_json;
using testing::RunningDaemon;
using testing::ScriptedSource;
using testing::TempDir;

constexpr int kSourcesTimeoutMs = 5000;

/// The next ORIENTATION record (other classes skipped), or NOTHING.
json next_orientation(Connection& c) {
  for (;;) {
    json j = read_json(c);
    if (j["class"] == "ORIENTATION" || j["class"] == "NOTHING") return j;
  }
}

json sources_status(Connection& c) {
  return json::parse(c.request(R"({"cmd":"status"})", "STATUS", kSourcesTimeoutMs));
}

/// One sample per millisecond of host time, without end: a paced device.
class TickingSource final : public drivers::Source {
 public:
  [[nodiscard]] std::string describe() const override { return "ticking test source"; }
  std::optional<std::int64_t> step(std::int64_t now_ns,
                                   std::vector<drivers::Sample>& out) override {
    if (next_ns_ == 0) next_ns_ = now_ns;
    while (next_ns_ <= now_ns) {
      drivers::Sample s = proto_;
      s.t_ns = next_ns_;
      out.push_back(s);
      next_ns_ += 1'000'000;
    }
    return next_ns_;
  }
  [[nodiscard]] drivers::SourceState state() const noexcept override {
    return drivers::SourceState::kStreaming;
  }
  [[nodiscard]] std::vector<drivers::Counter> counters() const override { return {}; }

 private:
  drivers::Sample proto_ = testing::turning_samples(1).front();
  std::int64_t next_ns_ = 0;
};

/// Delivers `good` samples, then ends with a failure.
class FailingSource final : public drivers::Source {
 public:
  explicit FailingSource(std::size_t good) : samples_(testing::turning_samples(good)) {}
  [[nodiscard]] std::string describe() const override { return "failing test source"; }
  std::optional<std::int64_t> step(std::int64_t now_ns,
                                   std::vector<drivers::Sample>& out) override {
    if (pos_ == samples_.size()) return std::nullopt;
    out.push_back(samples_[pos_++]);
    return now_ns + 1'000'000;
  }
  [[nodiscard]] drivers::SourceState state() const noexcept override {
    return pos_ == samples_.size() ? drivers::SourceState::kEnded
                                   : drivers::SourceState::kStreaming;
  }
  [[nodiscard]] std::string failure() const override {
    return pos_ == samples_.size() ? "emulated read error" : "";
  }
  [[nodiscard]] std::vector<drivers::Counter> counters() const override { return {}; }

 private:
  std::vector<drivers::Sample> samples_;
  std::size_t pos_ = 0;
};

Config two_source_config(const TempDir& dir) {
  Config cfg = testing::test_config(dir);
  cfg.sources.push_back({"imu1", "scripted:", {}, {}, {}, {}, {}});
  return cfg;
}

TEST(DaemonSources, EachSourceIsStreamedApartAndNamedInItsRecords) {
  TempDir dir;
  Config cfg = two_source_config(dir);
  cfg.wait_clients = 2;  // both watchers are there before the first sample
  std::vector<SourceParts> sources;
  sources.push_back(
      {"imu0", std::make_unique<ScriptedSource>(testing::turning_samples(300), 10, false), {}});
  sources.push_back(
      {"imu1", std::make_unique<ScriptedSource>(testing::turning_samples(200), 7, true), {}});
  RunningDaemon d(cfg, std::move(sources));

  Connection first = d.connect();
  ASSERT_EQ(read_json(first)["class"], "VERSION");
  first.send_line(R"({"cmd":"watch"})");
  const json w0 = read_json(first);
  EXPECT_EQ(w0["source"], "imu0") << w0.dump();
  Connection second = d.connect();
  ASSERT_EQ(read_json(second)["class"], "VERSION");
  second.send_line(R"({"cmd":"watch","source":"nope"})");
  const json refused = read_json(second);
  EXPECT_EQ(refused["class"], "ERROR");
  EXPECT_EQ(refused["message"], "watch: unknown source 'nope' (known: imu0, imu1)");
  second.send_line(R"({"cmd":"watch","source":"imu1"})");
  EXPECT_EQ(read_json(second)["source"], "imu1");

  for (std::uint64_t i = 0; i < 300; ++i) {
    const json r = next_orientation(first);
    ASSERT_EQ(r["seq"], i) << r.dump();
    ASSERT_EQ(r["source"], "imu0") << r.dump();
  }
  for (std::uint64_t i = 0; i < 200; ++i) {
    const json r = next_orientation(second);
    ASSERT_EQ(r["seq"], i) << r.dump();
    ASSERT_EQ(r["source"], "imu1") << r.dump();
  }
  // imu1 has ended: its watcher is told so, and stays connected; imu0 goes on, and the
  // daemon with it.
  EXPECT_EQ(read_json(second), (json{{"class", "END"}, {"reason", "source imu1 ended"}}));
  second.send_line(R"({"cmd":"poll"})");
  const json polled = read_json(second);
  EXPECT_EQ(polled["source"], "imu1") << polled.dump();
  EXPECT_EQ(polled["seq"], 199) << polled.dump();
  const json st = sources_status(second);
  ASSERT_EQ(st["sources"].size(), 2u) << st.dump();
  EXPECT_EQ(st["sources"][0]["name"], "imu0");
  EXPECT_EQ(st["sources"][0]["samples"], 300);
  EXPECT_EQ(st["sources"][1]["name"], "imu1");
  EXPECT_EQ(st["sources"][1]["samples"], 200);
  EXPECT_EQ(st["sources"][1]["state"], "ended") << st.dump();
  EXPECT_EQ(st["samples"], 300) << "the top-level fields stay the first source's";
  EXPECT_EQ(d.wait(0.2), -1) << "one source ended, the other is still there";
  EXPECT_EQ(d.stop(), 0) << d.log();
}

TEST(DaemonSources, AFailingSourceIsRestartedWhileTheOtherStreamsWithoutAGap) {
  TempDir dir;
  Config cfg = two_source_config(dir);
  cfg.wait_clients = 1;
  std::atomic<int> made{1};
  std::vector<SourceParts> sources;
  sources.push_back({"imu0", std::make_unique<TickingSource>(), {}});
  sources.push_back({"imu1", std::make_unique<FailingSource>(20), [&made] {
                       ++made;
                       return std::make_unique<FailingSource>(20);
                     }});
  RunningDaemon d(cfg, std::move(sources));
  Connection w = d.connect();
  ASSERT_EQ(read_json(w)["class"], "VERSION");
  w.send_line(R"({"cmd":"watch","source":"imu0"})");
  ASSERT_EQ(read_json(w)["class"], "WATCH");

  Connection probe = d.connect();
  ASSERT_EQ(read_json(probe)["class"], "VERSION");
  json st;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  do {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    st = sources_status(probe);
  } while (st["sources"][1]["restarts"].get<int>() < 3 && std::chrono::steady_clock::now() < until);
  ASSERT_GE(st["sources"][1]["restarts"].get<int>(), 3) << st.dump() << d.log();
  EXPECT_GE(made.load(), 4);
  EXPECT_EQ(st["sources"][0]["state"], "streaming") << st.dump();
  EXPECT_EQ(st["sources"][1]["failure"], "emulated read error") << st.dump();
  EXPECT_TRUE(st["sources"][0]["failure"].is_null()) << st.dump();

  // Every imu0 sample up to the status above reached its watcher, in order, none missing.
  const auto published = st["sources"][0]["samples"].get<std::uint64_t>();
  ASSERT_GT(published, 0u);
  for (std::uint64_t i = 0; i < published; ++i) {
    const json r = next_orientation(w);
    ASSERT_EQ(r["seq"], i) << r.dump();
    ASSERT_EQ(r["source"], "imu0") << r.dump();
  }
  EXPECT_NE(d.log().find("source imu1 (failing test source) failed: emulated read error; the "
                         "others go on"),
            std::string::npos)
      << d.log();
  EXPECT_EQ(d.stop(), 0) << d.log();
}

TEST(DaemonSources, WhenEverySourceHasFailedForGoodTheDaemonExitsOne) {
  TempDir dir;
  const auto gone = []() -> std::unique_ptr<drivers::Source> {
    throw std::runtime_error("no such device");
  };
  std::vector<SourceParts> sources;
  sources.push_back({"imu0", std::make_unique<FailingSource>(0), gone});
  sources.push_back({"imu1", std::make_unique<FailingSource>(0), gone});
  RunningDaemon d(two_source_config(dir), std::move(sources));
  // Bounded: kMaxRestarts attempts after 0.25, 0.5, 1 and 2 s.
  EXPECT_EQ(d.wait(30), 1) << d.log();
  EXPECT_NE(d.log().find("source imu0 (failing test source) failed: making the source again: no "
                         "such device; given up after 4 restarts without a sample"),
            std::string::npos)
      << d.log();
  EXPECT_NE(d.log().find("source imu1"), std::string::npos) << d.log();
  EXPECT_NE(d.log().find("every source failed or ended"), std::string::npos) << d.log();
}

}  // namespace
}  // namespace quatd::daemon
