// SPDX-License-Identifier: MIT
// The redundant output on simulated IMUs through the real pipeline and filter: no alarm from
// sound IMUs, and each fault (bias step, stuck axis, dropout) found, blamed on the right IMU and
// failed over without a jump.
#include "quatd/daemon/redundancy.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quatd/daemon/pipeline.hpp"
#include "quatd/sim/generator.hpp"
#include "quatd/sim/sim_options.hpp"

namespace quatd::daemon {
namespace {

using ::testing::HasSubstr;
using Kind = RedundancyEvent::Kind;

constexpr double kRedDeg = std::numbers::pi / 180.0;
constexpr double kRedRateHz = 100.0;

/// One simulated IMU (consumer noise, seed of its own) with its pipeline.
struct SimImu {
  SimImu(std::uint64_t seed, const std::vector<std::pair<std::string, std::string>>& faults)
      : generator(config(seed, faults)), pipeline(Calibration{}, params()) {}

  static sim::SimConfig config(std::uint64_t seed,
                               const std::vector<std::pair<std::string, std::string>>& faults) {
    sim::SimConfig c;
    std::vector<std::pair<std::string, std::string>> o = {
        {"motion", "sine"}, {"noise", "default"}, {"mag", "0"}, {"duration", "60"}};
    o.insert(o.end(), faults.begin(), faults.end());
    sim::apply_sim_options(c, o);
    c.rate_hz = kRedRateHz;
    c.seed = seed;
    return c;
  }
  static fusion::Params params() {
    fusion::Params p;
    p.use_mag = false;
    return p;
  }

  sim::Generator generator;
  Pipeline pipeline;
};

struct RedundantRun {
  std::vector<Snapshot> out;
  std::vector<std::size_t> out_member;  ///< which member each output came from
  std::vector<RedundancyEvent> events;
  std::vector<std::vector<Snapshot>> members;
};

/// Runs the IMUs side by side for `seconds` (host time = sample time).
RedundantRun run_imus(Redundancy& r, std::vector<std::unique_ptr<SimImu>>& imus, double seconds) {
  RedundantRun result;
  result.members.resize(imus.size());
  const auto end_ns = static_cast<std::int64_t>(seconds * 1e9);
  const auto step_ns = static_cast<std::int64_t>(1e9 / kRedRateHz);
  std::vector<std::optional<sim::SimSample>> next(imus.size());
  for (std::size_t i = 0; i < imus.size(); ++i)
    next[i] = imus[i]->generator.next();
  for (std::int64_t now = 0; now < end_ns; now += step_ns) {
    for (std::size_t i = 0; i < imus.size(); ++i) {
      while (next[i] && next[i]->sample.t_ns <= now) {
        const Snapshot& s = imus[i]->pipeline.process(next[i]->sample);
        result.members[i].push_back(s);
        if (auto o = r.feed(i, s, now)) {
          result.out.push_back(*o);
          result.out_member.push_back(i);
        }
        next[i] = imus[i]->generator.next();
      }
    }
    r.tick(now);
    for (auto& e : r.take_events())
      result.events.push_back(std::move(e));
  }
  return result;
}

RedundancySettings settings(std::size_t n) {
  RedundancySettings s;
  s.name = "imu";
  for (std::size_t i = 0; i < n; ++i)
    s.members.push_back("imu" + std::to_string(i));
  return s;
}

std::vector<std::unique_ptr<SimImu>> imus(
    std::vector<std::vector<std::pair<std::string, std::string>>> faults) {
  std::vector<std::unique_ptr<SimImu>> v;
  for (std::size_t i = 0; i < faults.size(); ++i)
    v.push_back(std::make_unique<SimImu>(11 + 7 * i, faults[i]));
  return v;
}

std::size_t count(const RedundantRun& r, Kind k) {
  std::size_t n = 0;
  for (const auto& e : r.events)
    n += e.kind == k ? 1 : 0;
  return n;
}

/// The output never turns by more between two records than the IMU it follows does, plus a
/// little: no jump at a failover.
void expect_no_jump(const RedundantRun& r) {
  for (std::size_t k = 1; k < r.out.size(); ++k) {
    const double step = fusion::angle_between(r.out[k - 1].q, r.out[k].q);
    // The rate the member itself reports over the interval bounds what a smooth output turns.
    const double dt = static_cast<double>(r.out[k].raw.t_ns - r.out[k - 1].raw.t_ns) * 1e-9;
    const double own = fusion::norm(r.out[k].rate) * dt;
    ASSERT_LT(step, own + 0.1 * kRedDeg) << "record " << k << " turned " << step / kRedDeg
                                         << "° where its IMU turned " << own / kRedDeg << "°";
  }
}

TEST(Redundancy, SoundImusRaiseNoAlarmAndTheOutputIsTheFirstOne) {
  Redundancy r(settings(2));
  auto v = imus({{}, {}});
  const RedundantRun res = run_imus(r, v, 60.0);
  EXPECT_TRUE(res.events.empty()) << res.events.front().reason;
  ASSERT_EQ(res.out.size(), res.members[0].size());
  for (std::size_t k = 0; k < res.out.size(); ++k) {
    ASSERT_EQ(res.out_member[k], 0u);
    ASSERT_EQ(res.out[k].q, res.members[0][k].q) << k;
    ASSERT_EQ(res.out[k].seq, k);
  }
}

TEST(Redundancy, ABiasStepOnTheImuInUseIsBlamedOnItAndFailedOverWithoutAJump) {
  Redundancy r(settings(2));
  auto v = imus({{{"gyro_bias_step", "0.05,0,0"}, {"gyro_bias_step_s", "20"}}, {}});
  const RedundantRun res = run_imus(r, v, 40.0);
  ASSERT_EQ(count(res, Kind::kExcluded), 1u);
  const auto& ex = *std::find_if(res.events.begin(), res.events.end(),
                                 [](const auto& e) { return e.kind == Kind::kExcluded; });
  EXPECT_EQ(ex.member, "imu0");
  EXPECT_THAT(ex.reason, HasSubstr("corrects"));
  const double found_s = static_cast<double>(ex.host_ns) * 1e-9 - 20.0;
  EXPECT_GT(found_s, 0.0);
  EXPECT_LT(found_s, 10.0);
  ASSERT_EQ(count(res, Kind::kFailover), 1u);
  EXPECT_EQ(res.out_member.back(), 1u);
  expect_no_jump(res);
  // Seconds after the failover the output's tilt is the sound IMU's.
  const auto vertical = [](const fusion::Quaternion& q) {
    return fusion::rotate(fusion::conjugate(q), fusion::Vec3{0, 0, 1});
  };
  EXPECT_LT(fusion::angle_between(vertical(res.out.back().q), vertical(res.members[1].back().q)),
            0.05 * kRedDeg);
  EXPECT_EQ(r.status()["in_use"], "imu1");
  EXPECT_EQ(r.status()["members"][0]["state"], "out");
}

TEST(Redundancy, AStuckGyroAxisIsNamed) {
  Redundancy r(settings(2));
  auto v = imus({{}, {{"gyro_stuck", "y"}, {"gyro_stuck_s", "15"}}});
  const RedundantRun res = run_imus(r, v, 25.0);
  ASSERT_EQ(count(res, Kind::kExcluded), 1u);
  EXPECT_EQ(res.events.front().member, "imu1");
  EXPECT_THAT(res.events.front().reason, HasSubstr("gyro y stuck"));
  EXPECT_EQ(count(res, Kind::kFailover), 0u);  // imu0 was in use all along
  for (const auto m : res.out_member)
    ASSERT_EQ(m, 0u);
}

TEST(Redundancy, ADropoutFailsOverAndTheImuComesBackWithoutASwitchBack) {
  Redundancy r(settings(2));
  auto v = imus({{{"dropout_s", "10,12"}}, {}});
  const RedundantRun res = run_imus(r, v, 30.0);
  ASSERT_GE(res.events.size(), 3u);
  EXPECT_EQ(res.events[0].kind, Kind::kExcluded);
  EXPECT_THAT(res.events[0].reason, HasSubstr("no sample"));
  EXPECT_NEAR(static_cast<double>(res.events[0].host_ns) * 1e-9, 10.1, 0.05);
  EXPECT_EQ(res.events[1].kind, Kind::kFailover);
  EXPECT_EQ(res.events[2].kind, Kind::kReadmitted);
  EXPECT_EQ(res.events[2].member, "imu0");
  EXPECT_EQ(count(res, Kind::kFailover), 1u);
  EXPECT_EQ(res.out_member.back(), 1u);
  expect_no_jump(res);
  for (std::size_t k = 1; k < res.out.size(); ++k)
    ASSERT_GT(res.out[k].raw.t_ns, res.out[k - 1].raw.t_ns);
}

TEST(Redundancy, OfThreeTheOneThatDisagreesWithBothOthersIsOut) {
  // A bias about the vertical: no accelerometer shows it, the vote does.
  Redundancy r(settings(3));
  auto v = imus({{}, {}, {{"gyro_bias_step", "0,0,0.05"}, {"gyro_bias_step_s", "10"}}});
  const RedundantRun res = run_imus(r, v, 20.0);
  ASSERT_EQ(count(res, Kind::kExcluded), 1u);
  EXPECT_EQ(res.events.front().member, "imu2");
  EXPECT_THAT(res.events.front().reason, HasSubstr("disagrees with imu0 and imu1"));
}

TEST(Redundancy, OfTwoADisagreementNoEvidenceSettlesIsReportedAndChangesNothing) {
  Redundancy r(settings(2));
  // Twice the bound, about the vertical of a level body at rest: no accelerometer can tell
  // which gyro is off.
  auto v =
      imus({{{"motion", "static"}},
            {{"motion", "static"}, {"gyro_bias_step", "0,0,0.07"}, {"gyro_bias_step_s", "10"}}});
  const RedundantRun res = run_imus(r, v, 20.0);
  EXPECT_EQ(count(res, Kind::kExcluded), 0u);
  ASSERT_EQ(count(res, Kind::kDisagreement), 1u);
  EXPECT_THAT(res.events.front().reason, HasSubstr("which one"));
  for (const auto m : res.out_member)
    ASSERT_EQ(m, 0u);
  EXPECT_TRUE(r.status()["disagreement"].get<bool>());
}

}  // namespace
}  // namespace quatd::daemon
