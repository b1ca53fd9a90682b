// SPDX-License-Identifier: MIT
// The checks compare what two IMUs on one rigid body must share whatever their mounting: the
// body rate (after each one's mounting and bias) and the vertical seen in the body frame
// (gravity is absolute for both). Headings are not compared: in 6D each filter's heading is
// arbitrary, in 9D it depends on each one's magnetic surroundings.
//
// Two IMUs that disagree do not say which is wrong, so blame needs evidence from each one
// alone: a silent IMU, a gyro axis that repeats its reading while the body turns, or the
// correction its own filter keeps applying beyond what its gyro says (a biased gyro is pulled
// back by its accelerometer all the time, a sound one hardly). With three or more, the one that
// disagrees with the others while they agree is out. A disagreement no evidence settles is
// reported and leaves the output where it is.
#include "quatd/daemon/redundancy.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "quatd/client/binary_frame.hpp"

namespace quatd::daemon {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kNsToS = 1e-9;
/// A correction larger than this in one step is a reset, tare or set_heading, not evidence.
constexpr double kMaxEvidenceStepRad = 0.2;

fusion::Vec3 body_vertical(const fusion::Quaternion& q) {
  return fusion::rotate(fusion::conjugate(q), fusion::Vec3{0.0, 0.0, 1.0});
}

/// q = swing ⊗ twist, twist about the earth's vertical (q is an earth-frame rotation).
fusion::Quaternion twist_about_vertical(const fusion::Quaternion& q) {
  const double n = std::hypot(q.w, q.z);
  if (n < 1e-12) return fusion::Quaternion{};
  return fusion::Quaternion{q.w / n, 0.0, 0.0, q.z / n};
}

}  // namespace

std::string_view to_string(RedundancyEvent::Kind kind) noexcept {
  switch (kind) {
    case RedundancyEvent::Kind::kExcluded:
      return "excluded";
    case RedundancyEvent::Kind::kReadmitted:
      return "readmitted";
    case RedundancyEvent::Kind::kFailover:
      return "failover";
    case RedundancyEvent::Kind::kDisagreement:
      return "disagreement";
  }
  return "?";
}

Redundancy::Redundancy(RedundancySettings settings) : settings_(std::move(settings)) {
  members_.resize(settings_.members.size());
  for (std::size_t i = 0; i < members_.size(); ++i)
    members_[i].name = settings_.members[i];
  disagree_since_.assign(members_.size() * members_.size(), -1);
}

std::optional<std::size_t> Redundancy::member_of(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < members_.size(); ++i)
    if (members_[i].name == name) return i;
  return std::nullopt;
}

void Redundancy::reset() {
  for (auto& mb : members_) {
    Member fresh;
    fresh.name = std::move(mb.name);
    fresh.exclusions = mb.exclusions;
    mb = std::move(fresh);
  }
  std::fill(disagree_since_.begin(), disagree_since_.end(), -1);
  in_use_.reset();
  offset_ = fusion::Quaternion{};
  last_out_.reset();
  undecided_ = false;
}

void Redundancy::update_member(Member& mb, const Snapshot& s, std::int64_t host_ns) {
  const double dt = mb.seen ? static_cast<double>(s.raw.t_ns - mb.last_t_ns) * kNsToS : 0.0;
  if (dt > 0.0) {
    const double a = dt / (settings_.rate_tau_s + dt);
    mb.rate_lp = mb.rate_lp + (s.rate - mb.rate_lp) * a;
    // What the filter did beyond its gyro over dt, as an earth-frame rotation.
    const fusion::Quaternion predicted = fusion::integrate(mb.q, s.rate, dt);
    const fusion::Vec3 c = fusion::to_rotation_vector(s.q * fusion::conjugate(predicted));
    if (fusion::norm(c) < kMaxEvidenceStepRad) {
      const double b = dt / (settings_.evidence_tau_s + dt);
      mb.evidence = mb.evidence + (c * (1.0 / dt) - mb.evidence) * b;
    }
    const double g[3] = {s.raw.gyro.x, s.raw.gyro.y, s.raw.gyro.z};
    const double h[3] = {mb.last_gyro.x, mb.last_gyro.y, mb.last_gyro.z};
    for (int k = 0; k < 3; ++k)
      mb.same_s[k] = g[k] == h[k] ? mb.same_s[k] + dt : 0.0;
  } else if (!mb.seen) {
    mb.rate_lp = s.rate;
  }
  mb.q = s.q;
  mb.flags = s.flags;
  mb.last_gyro = s.raw.gyro;
  mb.last_t_ns = s.raw.t_ns;
  mb.last_host_ns = host_ns;
  mb.seen = true;
}

bool Redundancy::disagree(const Member& a, const Member& b) const {
  const double rate = std::max(fusion::norm(a.rate_lp), fusion::norm(b.rate_lp));
  const double rate_bound =
      settings_.rate_bound_deg_s * kDeg + settings_.rate_scale_tolerance * rate;
  if (fusion::norm(a.rate_lp - b.rate_lp) > rate_bound) return true;
  return fusion::angle_between(body_vertical(a.q), body_vertical(b.q)) >
         settings_.tilt_bound_deg * kDeg;
}

std::optional<std::size_t> Redundancy::stuck_axis(const Member& mb) const {
  for (std::size_t k = 0; k < 3; ++k)
    if (mb.same_s[k] >= settings_.stuck_s) return k;
  return std::nullopt;
}

void Redundancy::exclude(std::size_t m, std::string why, std::int64_t host_ns) {
  auto& mb = members_[m];
  mb.in = false;
  mb.why_out = why;
  mb.agree_since_ns = -1;
  ++mb.exclusions;
  events_.push_back({RedundancyEvent::Kind::kExcluded, mb.name, "", std::move(why), host_ns});
}

void Redundancy::judge(std::int64_t host_ns) {
  const std::size_t n = members_.size();
  const auto live = [&](std::size_t i) {
    const auto& mb = members_[i];
    return mb.seen &&
           static_cast<double>(host_ns - mb.last_host_ns) * kNsToS <= settings_.dropout_s;
  };
  for (std::size_t i = 0; i < n; ++i) {
    auto& mb = members_[i];
    if (mb.in && mb.seen && !live(i)) {
      exclude(i,
              fmt::format("no sample for {:.2f} s",
                          static_cast<double>(host_ns - mb.last_host_ns) * kNsToS),
              host_ns);
    }
  }
  // Which pairs disagree now, and which have for persist_s.
  const auto persist_ns = static_cast<std::int64_t>(settings_.persist_s * 1e9);
  std::vector<char> now(n * n, 0), lasting(n * n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      auto& since = disagree_since_[i * n + j];
      const bool d = live(i) && live(j) && disagree(members_[i], members_[j]);
      if (!d) {
        since = -1;
        continue;
      }
      if (since < 0) since = host_ns;
      now[i * n + j] = now[j * n + i] = 1;
      if (host_ns - since >= persist_ns) lasting[i * n + j] = lasting[j * n + i] = 1;
    }
  }
  std::vector<std::size_t> in;
  for (std::size_t i = 0; i < n; ++i)
    if (members_[i].in && live(i)) in.push_back(i);
  bool any_lasting = false;
  if (in.size() >= 3) {
    // The one that disagrees with more of the others than any other does, and with at least
    // two, is out; then look again among the rest.
    for (;;) {
      std::size_t worst = n, worst_count = 0;
      bool tie = false;
      for (const auto i : in) {
        std::size_t c = 0;
        for (const auto j : in)
          c += lasting[i * n + j];
        if (c > worst_count) {
          worst = i, worst_count = c, tie = false;
        } else if (c == worst_count && c > 0) {
          tie = true;
        }
      }
      if (worst_count == 0) break;
      any_lasting = true;
      if (worst_count < 2 || tie) break;
      std::vector<std::string> others;
      for (const auto j : in)
        if (lasting[worst * n + j]) others.push_back(members_[j].name);
      exclude(worst, fmt::format("disagrees with {}", fmt::join(others, " and ")), host_ns);
      std::erase(in, worst);
      if (in.size() < 3) break;
    }
  }
  if (in.size() == 2 && lasting[in[0] * n + in[1]]) {
    any_lasting = true;
    const std::size_t a = in[0], b = in[1];
    // A repeating axis counts only while the other IMU turns about it: at rest a quiet,
    // coarsely quantised gyro repeats its readings too.
    const auto turning_apart = [&](std::optional<std::size_t> k) -> std::optional<std::size_t> {
      if (!k) return std::nullopt;
      const fusion::Vec3 d = members_[a].rate_lp - members_[b].rate_lp;
      const double dk = *k == 0 ? d.x : *k == 1 ? d.y : d.z;
      return std::abs(dk) > settings_.rate_bound_deg_s * kDeg ? k : std::nullopt;
    };
    const auto sa = turning_apart(stuck_axis(members_[a]));
    const auto sb = turning_apart(stuck_axis(members_[b]));
    const double ea = fusion::norm(members_[a].evidence), eb = fusion::norm(members_[b].evidence);
    const double floor = settings_.evidence_floor_deg_s * kDeg;
    const auto blame = [&](std::size_t culprit, std::size_t other, const std::string& why) {
      exclude(culprit, fmt::format("disagrees with {}: {}", members_[other].name, why), host_ns);
    };
    if (sa.has_value() != sb.has_value()) {
      const std::size_t culprit = sa ? a : b;
      blame(culprit, culprit == a ? b : a,
            fmt::format("gyro {} stuck", static_cast<char>('x' + *(sa ? sa : sb))));
    } else if (ea > settings_.evidence_ratio * eb && ea > floor) {
      blame(a, b,
            fmt::format("its filter corrects {:.2f} °/s beyond its gyro, {}'s {:.2f} °/s",
                        ea / kDeg, members_[b].name, eb / kDeg));
    } else if (eb > settings_.evidence_ratio * ea && eb > floor) {
      blame(b, a,
            fmt::format("its filter corrects {:.2f} °/s beyond its gyro, {}'s {:.2f} °/s",
                        eb / kDeg, members_[a].name, ea / kDeg));
    } else if (!undecided_) {
      undecided_ = true;
      events_.push_back({RedundancyEvent::Kind::kDisagreement, members_[a].name, members_[b].name,
                         "no evidence says which one is at fault", host_ns});
    }
  }
  if (!any_lasting) undecided_ = false;
  // One left out comes back once it has agreed with every member in for readmit_s.
  const auto readmit_ns = static_cast<std::int64_t>(settings_.readmit_s * 1e9);
  for (std::size_t i = 0; i < n; ++i) {
    auto& mb = members_[i];
    if (mb.in) continue;
    bool agrees = live(i);
    for (std::size_t j = 0; agrees && j < n; ++j)
      if (j != i && members_[j].in && now[i * n + j]) agrees = false;
    if (!agrees || stuck_axis(mb)) {
      mb.agree_since_ns = -1;
      continue;
    }
    if (mb.agree_since_ns < 0) mb.agree_since_ns = host_ns;
    if (host_ns - mb.agree_since_ns >= readmit_ns) {
      mb.in = true;
      mb.why_out.clear();
      events_.push_back({RedundancyEvent::Kind::kReadmitted, mb.name, "",
                         fmt::format("agreed for {:.1f} s", settings_.readmit_s), host_ns});
    }
  }
  choose(host_ns);
}

void Redundancy::choose(std::int64_t host_ns) {
  if (in_use_ && members_[*in_use_].in) return;  // no needless switch back
  std::optional<std::size_t> next;
  for (std::size_t i = 0; i < members_.size() && !next; ++i)
    if (members_[i].in && members_[i].seen) next = i;
  if (!next) return;  // nothing better: stay on the last (its output stops with it)
  if (!in_use_ || !last_out_) {
    in_use_ = next;
    return;
  }
  const Member& to = members_[*next];
  events_.push_back({RedundancyEvent::Kind::kFailover, to.name, members_[*in_use_].name,
                     members_[*in_use_].why_out, host_ns});
  ++failovers_;
  // The output continues from where it was: offset ⊗ q_new = the last output. In 9D (both
  // headings tied to north) the whole offset decays; otherwise its heading part stays, as
  // the new IMU's heading is only its own.
  offset_ = fusion::normalized(last_out_->q * fusion::conjugate(to.q));
  keep_heading_offset_ =
      !((last_out_->flags & client::kFlagHeadingValid) && (to.flags & client::kFlagHeadingValid));
  in_use_ = next;
}

std::optional<Snapshot> Redundancy::feed(std::size_t m, const Snapshot& s, std::int64_t host_ns) {
  update_member(members_[m], s, host_ns);
  judge(host_ns);
  if (!in_use_ || *in_use_ != m) return std::nullopt;
  if (last_out_ && s.raw.t_ns <= last_out_->raw.t_ns) return std::nullopt;
  if (last_out_) {
    const double dt = static_cast<double>(s.raw.t_ns - last_out_->raw.t_ns) * kNsToS;
    // First order in dt/τ: each step slerps the offset toward what it decays to.
    const double keep = settings_.blend_tau_s / (settings_.blend_tau_s + dt);
    if (keep_heading_offset_) {
      const fusion::Quaternion twist = twist_about_vertical(offset_);
      const fusion::Quaternion swing = offset_ * fusion::conjugate(twist);
      offset_ = fusion::normalized(fusion::slerp(fusion::Quaternion{}, swing, keep) * twist);
    } else {
      offset_ = fusion::slerp(fusion::Quaternion{}, offset_, keep);
    }
  }
  Snapshot out = s;
  // Exactly the member's until a failover has made an offset.
  if (failovers_ != 0) out.q = fusion::normalized(offset_ * s.q);
  out.seq = seq_++;
  last_out_ = out;
  return out;
}

void Redundancy::tick(std::int64_t host_ns) {
  judge(host_ns);
}

std::vector<RedundancyEvent> Redundancy::take_events() {
  return std::exchange(events_, {});
}

nlohmann::json Redundancy::status() const {
  nlohmann::json members = nlohmann::json::array();
  for (const auto& mb : members_) {
    nlohmann::json j = {{"name", mb.name},
                        {"state", !mb.seen ? "waiting"
                                  : mb.in  ? "in"
                                           : "out"},
                        {"exclusions", mb.exclusions},
                        {"correction_deg_s", fusion::norm(mb.evidence) / kDeg}};
    if (!mb.in) j["reason"] = mb.why_out;
    members.push_back(std::move(j));
  }
  return {{"name", settings_.name},
          {"in_use", in_use_ ? nlohmann::json(members_[*in_use_].name) : nlohmann::json()},
          {"failovers", failovers_},
          {"disagreement", undecided_},
          {"offset_deg", fusion::angle_between(offset_, fusion::Quaternion{}) / kDeg},
          {"members", std::move(members)}};
}

}  // namespace quatd::daemon
