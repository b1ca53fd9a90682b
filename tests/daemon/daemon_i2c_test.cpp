// SPDX-License-Identifier: MIT
// The real quatd on emulated I2C chips (`sim:?...&chip=NAME`): the production I2C driver reads
// sim's register models, and scheduled faults hit them while the daemon runs. For NAK bursts,
// bus errors, a chip that resets itself, FIFO overflow and a stuck data-ready line, on chips of
// three families: the daemon keeps running, `status` counts each fault and what the driver did,
// the watching client keeps its connection and receives finite records again after recovery;
// many fault cycles leave VmRSS flat, and under AddressSanitizer LeakSanitizer checks the exit.
// Each chip's fused output reaches the tilt of the generated truth. Every wait is bounded.
#include <signal.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../recording/temp_file.hpp"
#include "daemon_probe.hpp"
#include "daemon_process.hpp"
#include "e2e_client.hpp"
#include "quatd/client/connection.hpp"

namespace quatd::testing {
namespace {

using client::Connection;
using nlohmann::json;

constexpr int kTimeoutMs = 10000;
constexpr double kDeg = 180.0 / std::numbers::pi;

long counter(const json& s, const char* name) {
  return s["source"]["counters"].value(name, -1L);
}

/// Reads what the watcher has been sent (at most 10 000 lines, each finite), until the stream
/// pauses for a millisecond: keeps the daemon's queue for it short.
void drain(Connection& watcher) {
  for (int i = 0; i < 10000; ++i) {
    const client::Message m = watcher.read_line(1);
    if (m.kind != client::Message::Kind::kLine) return;
    const json j = json::parse(m.data);
    if (j["class"] == "ORIENTATION") {
      EXPECT_TRUE(all_finite_numbers(j["q"])) << m.data;
    }
  }
}

/// Waits (bounded) for `n` records on `watcher` newer than the one `probe` polls now: they
/// were published after this call began. Every record read must be finite.
void expect_fresh_records(Connection& watcher, Connection& probe, std::size_t n,
                          const std::string& what) {
  long seq = -1;  // before the first sample the daemon has nothing to poll: every record is new
  try {
    seq = json::parse(probe.request(R"({"cmd":"poll"})", "ORIENTATION", kTimeoutMs))
              .value("seq", -1L);
  } catch (const std::runtime_error&) {
  }
  std::size_t fresh = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (fresh < n && std::chrono::steady_clock::now() < until) {
    const client::Message m = watcher.read_line(1000);
    if (m.kind == client::Message::Kind::kClosed) break;
    if (m.kind != client::Message::Kind::kLine) continue;
    const json j = json::parse(m.data);
    if (j["class"] != "ORIENTATION") continue;
    EXPECT_TRUE(all_finite_numbers(j["q"])) << m.data;
    if (j.value("seq", 0L) > seq) ++fresh;
  }
  EXPECT_GE(fresh, n) << what;
}

struct FaultPhase {
  const char* name;
  std::function<bool(const json&)> happened;  ///< the fault was injected and the driver saw it
};

struct ChipCase {
  std::string name;
  std::string chip;
  std::string rate;
  /// How GoogleTest shows the parameter (else it dumps the object's bytes).
  friend void PrintTo(const ChipCase& c, std::ostream* os) {
    *os << c.chip << " at " << c.rate << " Hz";
  }
};

class DaemonI2cFaults : public ::testing::TestWithParam<ChipCase> {};

TEST_P(DaemonI2cFaults, EveryFaultIsSurvivedCountedAndFollowedByFreshRecords) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  const std::string uri = "sim:?motion=rotation&rate=" + GetParam().rate +
                          "&chip=" + GetParam().chip +
                          "&drdy=1&check_ms=10&faults=nak@0.5,bus_error@1+0.2,reset@1.8,"
                          "fifo_overflow@2.4,drdy_stuck@2.8+0.5";
  ChildProcess d(quatd_args(sock, uri), child_env(), dir.file("quatd.log"));
  Connection watcher = watch(sock, R"({"cmd":"watch"})");
  Connection probe = connect_when_ready(sock);
  ASSERT_EQ(read_json(probe)["class"], "VERSION");
  expect_fresh_records(watcher, probe, 20, "before any fault");

  const std::vector<FaultPhase> phases = {
      {"NAK burst",
       [](const json& s) {
         return counter(s, "injected_nak") >= 1 && counter(s, "bad_transfer") >= 1;
       }},
      {"bus errors",
       [](const json& s) {
         return counter(s, "injected_bus_error") >= 1 && counter(s, "resets") >= 1;
       }},
      {"self-reset",
       [](const json& s) {
         return counter(s, "injected_reset") >= 1 && counter(s, "resets") >= 2;
       }},
      {"FIFO overflow",
       [](const json& s) {
         return counter(s, "injected_fifo_overflow") >= 1 && counter(s, "fifo_overflow") >= 1;
       }},
      {"stuck data-ready",
       [](const json& s) {
         return counter(s, "injected_drdy_stuck") >= 1 && counter(s, "drdy_fallbacks") >= 1;
       }},
  };
  for (const auto& phase : phases) {
    const json seen = status_until(probe, phase.happened);
    ASSERT_TRUE(phase.happened(seen)) << phase.name << ": " << seen.dump() << "\n" << d.log();
    const json back =
        status_until(probe, [](const json& s) { return s["source"]["state"] == "streaming"; });
    EXPECT_EQ(back["source"]["state"], "streaming") << phase.name << ": " << back.dump();
    expect_fresh_records(watcher, probe, 20, phase.name);
    ASSERT_TRUE(d.running()) << phase.name << "\n" << d.log();
  }
  // The line came back: edges are counted again after the stuck window.
  const long edges = counter(status(probe), "drdy_edges");
  const json later = status_until(probe, [&](const json& s) {
    return counter(s, "drdy_edges") > edges + 50 && s["state"] == "streaming";
  });
  EXPECT_GT(counter(later, "drdy_edges"), edges + 50) << later.dump();
  EXPECT_EQ(later["source"]["counters"].value("drdy_fallbacks", 0L), 1L) << later.dump();
  expect_fresh_records(watcher, probe, 20, "at the end");

  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();
}

INSTANTIATE_TEST_SUITE_P(Chips, DaemonI2cFaults,
                         ::testing::Values(ChipCase{"Mpu6500", "mpu6500", "200"},
                                           ChipCase{"Lsm6dsox", "lsm6dsox", "208"},
                                           ChipCase{"Bmi160", "bmi160", "200"}),
                         [](const auto& param_info) { return param_info.param.name; });

TEST(DaemonI2cFaultCycles, ManyFaultCyclesLeaveTheMemoryFlat) {
  TempDir dir;
  const std::string sock = dir.file("q.sock");
  // One cycle of every fault per emulated second, five emulated seconds per second.
  const std::string uri =
      "sim:?motion=sine&rate=200&chip=mpu6500&drdy=1&check_ms=10&speed=5&fault_repeat=1&"
      "faults=nak@0.05,bus_error@0.1+0.1,reset@0.4,fifo_overflow@0.6,drdy_stuck@0.7+0.2";
  ChildProcess d(quatd_args(sock, uri), child_env(), dir.file("quatd.log"));
  Connection watcher = watch(sock, R"({"cmd":"watch"})");
  Connection probe = connect_when_ready(sock);
  ASSERT_EQ(read_json(probe)["class"], "VERSION");
  // Waits until `cycles` resets were injected, reading the stream meanwhile.
  const auto until_cycles = [&](long cycles) {
    json s;
    for (int tries = 0; tries < 1000; ++tries) {
      drain(watcher);
      s = status(probe);
      if (counter(s, "injected_reset") >= cycles) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return s;
  };
  const json warm = until_cycles(3);
  ASSERT_GE(counter(warm, "injected_reset"), 3) << warm.dump() << "\n" << d.log();
  const long rss_warm = rss_kib(d.pid());
  const json end = until_cycles(23);
  ASSERT_GE(counter(end, "injected_reset"), 23) << end.dump();
  const long rss_end = rss_kib(d.pid());
  // Twenty cycles of re-initialisations, overflows and fallbacks later.
  EXPECT_GE(counter(end, "resets") - counter(warm, "resets"), 20) << end.dump();
  EXPECT_GE(counter(end, "drdy_fallbacks") - counter(warm, "drdy_fallbacks"), 15) << end.dump();
  ASSERT_GT(rss_warm, 0);
  std::printf("[ figures  ] VmRSS %ld KiB after 3 fault cycles, %ld KiB after %ld\n", rss_warm,
              rss_end, counter(end, "injected_reset"));
  // Generous (AddressSanitizer's 8 MiB quarantine may still be filling): a leak of 800 KiB per
  // fault cycle would show.
  EXPECT_LT(rss_end - rss_warm, 16 * 1024)
      << "VmRSS " << rss_warm << " KiB → " << rss_end << " KiB";
  expect_fresh_records(watcher, probe, 50, "after the cycles");
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait(20), 0) << d.log();  // under ASan, LeakSanitizer makes a leak exit non-zero
}

// A body tilted by pitch 20°, roll −30° turning at 90 °/s about its own z axis: that axis keeps
// its angle to the vertical, acos(cos 20° cos 30°) = 35.5°, whatever the free 6D heading. Each
// chip's daemon must report that angle within 2° once the filter has converged.
TEST(DaemonI2cSim, EveryEmulatedChipReachesTheTiltOfTheTruth) {
  struct Chip {
    const char* name;
    const char* rate;
  };
  const Chip chips[] = {{"mpu6050", "200"},  {"mpu6500", "200"},   {"mpu9250", "200"},
                        {"mpu9255", "200"},  {"icm42688p", "200"}, {"bmi160", "200"},
                        {"lsm6dsox", "208"}, {"lsm6ds3", "208"},   {"lsm6dsl", "208"}};
  TempDir dir;
  std::vector<std::unique_ptr<ChildProcess>> daemons;
  for (const auto& c : chips) {
    const std::string uri = std::string("sim:?motion=rotation&rate_dps=90&pitch_deg=20&") +
                            "roll_deg=-30&mag=0&speed=2&rate=" + c.rate + "&chip=" + c.name;
    daemons.push_back(
        std::make_unique<ChildProcess>(quatd_args(dir.file(std::string(c.name) + ".sock"), uri),
                                       child_env(), dir.file(std::string(c.name) + ".log")));
  }
  const double truth_deg = std::acos(std::cos(20 / kDeg) * std::cos(30 / kDeg)) * kDeg;
  for (std::size_t i = 0; i < daemons.size(); ++i) {
    SCOPED_TRACE(chips[i].name);
    Connection c = connect_when_ready(dir.file(std::string(chips[i].name) + ".sock"));
    ASSERT_EQ(read_json(c)["class"], "VERSION");
    // Converged: out of the initial phase and a few emulated seconds in.
    const json s = status_until(c, [](const json& st) {
      return st["filter"]["initializing"] == false && st["filter"]["samples"].get<long>() > 800;
    });
    ASSERT_GT(s["filter"]["samples"].get<long>(), 800) << s.dump() << daemons[i]->log();
    const json r = json::parse(c.request(R"({"cmd":"poll"})", "ORIENTATION", kTimeoutMs));
    ASSERT_TRUE(all_finite_numbers(r["q"])) << r.dump();
    const double x = r["q"][1], y = r["q"][2];
    // The body z axis in the earth frame has z component R22 = 1 − 2 (x² + y²).
    const double tilt_deg = std::acos(std::clamp(1 - 2 * (x * x + y * y), -1.0, 1.0)) * kDeg;
    std::printf("[ figures  ] %-9s body-z tilt %.2f deg (truth %.2f)\n", chips[i].name, tilt_deg,
                truth_deg);
    EXPECT_NEAR(tilt_deg, truth_deg, 2.0) << r.dump();
    daemons[i]->signal(SIGTERM);
  }
  for (std::size_t i = 0; i < daemons.size(); ++i)
    EXPECT_EQ(daemons[i]->wait(20), 0) << chips[i].name << "\n" << daemons[i]->log();
}

TEST(DaemonI2cSim, ABadFaultScheduleExitsTwoNamingTheEntry) {
  TempDir dir;
  ChildProcess d(quatd_args(dir.file("q.sock"), "sim:?chip=mpu6500&faults=nak@1,melt@2"),
                 child_env(), dir.file("quatd.log"));
  EXPECT_EQ(d.wait(20), 2) << d.log();
  EXPECT_NE(d.log().find("'melt@2'"), std::string::npos) << d.log();
  ChildProcess e(quatd_args(dir.file("r.sock"), "sim:?chip=auto"), child_env(),
                 dir.file("quatd2.log"));
  EXPECT_EQ(e.wait(20), 2) << e.log();
  EXPECT_NE(e.log().find("emulate="), std::string::npos) << e.log();
}

}  // namespace
}  // namespace quatd::testing
