// SPDX-License-Identifier: MIT
// Filter::update over arbitrary samples: any bit pattern in any channel (NaN, infinities,
// huge and denormal values), saturation flags, irregular, repeated and backward times, with
// and without a magnetometer. The orientation must stay unit and finite throughout, and a
// clean segment afterwards (the sensor at rest at a known attitude) must bring the tilt back
// to the truth within a bounded time.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <span>

#include "fuzz_check.hpp"
#include "quatd/fusion/error_metrics.hpp"
#include "quatd/fusion/filter.hpp"

namespace {

using namespace quatd::fusion;

// Reads the input as a stream of fields; past its end every read gives zero bytes.
class Bytes {
 public:
  explicit Bytes(std::span<const std::uint8_t> data) : data_(data) {}
  [[nodiscard]] bool empty() const { return pos_ >= data_.size(); }
  template <class T>
  T take() {
    T v{};
    std::uint8_t raw[sizeof(T)] = {};
    for (std::size_t i = 0; i < sizeof(T) && pos_ < data_.size(); ++i)
      raw[i] = data_[pos_++];
    std::memcpy(&v, raw, sizeof(T));
    return v;
  }

 private:
  std::span<const std::uint8_t> data_;
  std::size_t pos_ = 0;
};

// A value for one channel: mostly plausible numbers (so that the fuzzer reaches the filter's
// states), sometimes any double at all.
double channel(Bytes& in, std::uint8_t mode, double scale) {
  if (mode & 1) return in.take<double>();
  return static_cast<double>(in.take<std::int16_t>()) * scale;
}

Vec3 vec(Bytes& in, std::uint8_t mode, double scale) {
  return {channel(in, mode, scale), channel(in, mode >> 1, scale), channel(in, mode >> 2, scale)};
}

void check(const Filter& f) {
  const Quaternion q = f.orientation();
  quatd::fuzz::require(is_finite(q), "orientation not finite");
  quatd::fuzz::require(std::fabs(norm(q) - 1.0) < 1e-6, "orientation not unit");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in({data, size});
  Params p;
  p.use_mag = (in.take<std::uint8_t>() & 1) != 0;
  Filter f(p);
  std::int64_t t_ns = 1'000'000'000;
  // At most a few thousand samples, so one input stays fast.
  for (int n = 0; !in.empty() && n < 4000; ++n) {
    const auto kind = in.take<std::uint8_t>();
    // Steps of 0..655 ms (past max_gap_s too), a repeated time or one going back.
    const auto step = in.take<std::uint16_t>();
    if (kind & 0x80) {
      t_ns -= static_cast<std::int64_t>(step) * 1000;
    } else {
      t_ns += static_cast<std::int64_t>(step) * 10'000;
    }
    ImuSample s;
    s.t_ns = t_ns;
    // int16 scales: ±32768 counts → ±9.4 rad/s, ±160 m/s², ±3277 µT.
    s.gyro = vec(in, kind, 2.9e-4);
    s.accel = vec(in, kind >> 3, 4.9e-3);
    if (kind & 0x40) s.mag = vec(in, in.take<std::uint8_t>(), 0.1);
    s.saturated = (kind & 0x20) != 0 && (kind & 0x01) != 0;
    f.update(s);
    check(f);
  }

  // The clean segment: 30 s at rest, at 200 Hz, on a tilted attitude. A gap first, so that
  // the segment never starts with a time the fuzz input left behind.
  const Quaternion truth = from_euler({0.5, -0.4, 0.3});
  const Vec3 accel = rotate(conjugate(truth), Vec3{0.0, 0.0, p.gravity_m_s2});
  const Vec3 mag = rotate(conjugate(truth), Vec3{0.0, 19.0, -45.0});
  t_ns += 10'000'000;
  double worst_late_deg = 0.0;
  for (int i = 0; i < 6000; ++i) {
    t_ns += 5'000'000;
    ImuSample s;
    s.t_ns = t_ns;
    s.accel = accel;
    if (p.use_mag) s.mag = mag;
    f.update(s);
    check(f);
    // A corrupted bias (at most the bound, 2 deg/s) is relearned at rest, the tilt follows
    // gravity with τ 2.5 s: after 20 s both are long settled.
    if (i >= 4000) {
      const double e =
          orientation_error(f.orientation(), truth).inclination_rad * 180.0 / std::numbers::pi;
      worst_late_deg = std::max(worst_late_deg, e);
    }
  }
  quatd::fuzz::require(f.diagnostics().samples > 0, "clean samples not accepted");
  quatd::fuzz::require(worst_late_deg < 0.5, "tilt did not recover in a clean segment");
  return 0;
}
