// SPDX-License-Identifier: MIT
// Redundancy: one orientation output from several IMUs on the same rigid body. Their body
// rates and tilts are cross-checked, an IMU that disagrees beyond the bounds and is shown to be
// the one at fault is left out, and the output fails over to the next IMU without a jump.
// docs/drivers.md "A redundant output" gives the rules and their reasons.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "quatd/daemon/snapshot.hpp"
#include "quatd/fusion/quaternion.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::daemon {

struct RedundancySettings {
  std::string name;                  ///< the output's source name, e.g. "imu"
  std::vector<std::string> members;  ///< source names, in order of preference, at least two
  /// Two IMUs disagree when their low-passed body rates differ by more than
  /// rate_bound + rate_scale_tolerance · |rate| ...
  double rate_bound_deg_s = 2.0;
  double rate_scale_tolerance = 0.03;
  /// ... or their tilts (the vertical seen in the body frame) by more than this.
  double tilt_bound_deg = 3.0;
  double rate_tau_s = 0.1;  ///< low-pass of the rates compared
  double persist_s = 0.2;   ///< how long a disagreement must last to count
  double dropout_s = 0.1;   ///< an IMU silent this long is out
  double readmit_s = 5.0;   ///< an IMU left out comes back after agreeing this long
  /// Evidence of who is at fault when two IMUs disagree: the orientation correction each one's
  /// filter applies beyond its own gyro, low-passed with this time constant ...
  double evidence_tau_s = 1.0;
  /// ... must be this many times the other's and above evidence_floor to blame one.
  double evidence_ratio = 2.0;
  double evidence_floor_deg_s = 0.1;
  /// A gyro axis that repeats its reading exactly this long while the other IMU turns about
  /// it is stuck.
  double stuck_s = 0.25;
  /// After a failover the output's offset to the new IMU decays with this time constant.
  double blend_tau_s = 1.0;
};

/// What happened to the redundant output, for its watchers and the log.
struct RedundancyEvent {
  enum class Kind { kExcluded, kReadmitted, kFailover, kDisagreement };
  Kind kind = Kind::kExcluded;
  std::string member;  ///< the IMU excluded, readmitted, or failed over to
  std::string from;    ///< kFailover: the IMU the output came from
  std::string reason;
  std::int64_t host_ns = 0;
};

[[nodiscard]] std::string_view to_string(RedundancyEvent::Kind kind) noexcept;

class Redundancy {
 public:
  /// `settings.members` must name at least two distinct sources (checked by the configuration).
  explicit Redundancy(RedundancySettings settings);

  [[nodiscard]] const RedundancySettings& settings() const noexcept { return settings_; }
  /// The member number of source `name`, or nullopt when it is not a member.
  [[nodiscard]] std::optional<std::size_t> member_of(std::string_view name) const noexcept;

  /// Feeds member `m`'s next snapshot, at host time `host_ns`; returns the output's snapshot
  /// when it comes from the member in use (sample times never go back across a failover).
  std::optional<Snapshot> feed(std::size_t m, const Snapshot& s, std::int64_t host_ns);
  /// Notes the passing of time without a sample (members that went silent drop out).
  void tick(std::int64_t host_ns);

  /// Events since the last call.
  std::vector<RedundancyEvent> take_events();
  /// The member in use, or nullopt before any sample.
  [[nodiscard]] std::optional<std::size_t> in_use() const noexcept { return in_use_; }
  [[nodiscard]] bool member_in(std::size_t m) const noexcept { return members_[m].in; }
  /// The STATUS object: members with their state and reason, the one in use, counters.
  [[nodiscard]] nlohmann::json status() const;
  /// Starts again (a reset of every member): no history, every member in.
  void reset();

 private:
  struct Member {
    std::string name;
    bool seen = false;
    bool in = true;
    std::string why_out;
    std::int64_t last_host_ns = 0;
    std::int64_t last_t_ns = 0;
    fusion::Quaternion q;     ///< latest orientation
    fusion::Vec3 rate_lp;     ///< low-passed body rate, rad/s
    fusion::Vec3 evidence;    ///< low-passed correction rate beyond its own gyro, rad/s (ENU)
    fusion::Vec3 last_gyro;   ///< raw gyro, to see a stuck axis
    std::uint16_t flags = 0;  ///< of its latest snapshot
    double same_s[3] = {0.0, 0.0, 0.0};  ///< how long each raw gyro axis has repeated, s
    std::int64_t agree_since_ns = -1;    ///< left out: agreeing with every member in since
    std::uint64_t exclusions = 0;
  };
  /// How long each pair has disagreed: [i * n + j], i < j; -1 agreeing.
  std::vector<std::int64_t> disagree_since_;

  void update_member(Member& mb, const Snapshot& s, std::int64_t host_ns);
  [[nodiscard]] bool disagree(const Member& a, const Member& b) const;
  [[nodiscard]] std::optional<std::size_t> stuck_axis(const Member& mb) const;
  void judge(std::int64_t host_ns);
  void exclude(std::size_t m, std::string why, std::int64_t host_ns);
  void choose(std::int64_t host_ns);

  RedundancySettings settings_;
  std::vector<Member> members_;
  std::optional<std::size_t> in_use_;
  /// Output = offset ⊗ member's q; set at a failover so that the output does not jump.
  fusion::Quaternion offset_;
  bool keep_heading_offset_ = true;
  std::optional<Snapshot> last_out_;
  std::uint64_t seq_ = 0;
  std::uint64_t failovers_ = 0;
  bool undecided_ = false;  ///< a disagreement no evidence could settle is going on
  std::vector<RedundancyEvent> events_;
};

}  // namespace quatd::daemon
