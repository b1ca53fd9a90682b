// SPDX-License-Identifier: MIT
// Helpers shared by the fuzz targets: an invariant check that aborts (libFuzzer keeps the
// input), and a parser driver that feeds the same bytes whole and in input-derived chunks.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <span>
#include <vector>

#include "quatd/drivers/protocols/protocol.hpp"

namespace quatd::fuzz {

/// Aborts with `what` when `ok` is false, so that libFuzzer records the input as a crash.
inline void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
  std::abort();
}

/// Equal, or both NaN: samples may legitimately carry NaN (IMUF floats) and must still
/// compare equal across chunkings.
inline bool same(double a, double b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}
inline bool same(const fusion::Vec3& a, const fusion::Vec3& b) {
  return same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z);
}
inline bool same(const fusion::Quaternion& a, const fusion::Quaternion& b) {
  return same(a.w, b.w) && same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z);
}
template <class T>
bool same(const std::optional<T>& a, const std::optional<T>& b) {
  return a.has_value() == b.has_value() && (!a || same(*a, *b));
}
inline bool same(const drivers::protocols::DeviceSample& a,
                 const drivers::protocols::DeviceSample& b) {
  return a.t_dev_ns == b.t_dev_ns && same(a.gyro, b.gyro) && same(a.accel, b.accel) &&
         same(a.mag, b.mag) && same(a.temp_c, b.temp_c) &&
         same(a.device_orientation, b.device_orientation) && a.flags == b.flags &&
         a.lost_before == b.lost_before;
}

struct Parsed {
  std::vector<drivers::protocols::DeviceSample> samples;
  std::vector<std::uint64_t> counters;
};

inline Parsed collect(drivers::protocols::Parser& p,
                      std::vector<drivers::protocols::DeviceSample> s) {
  Parsed r{std::move(s), {}};
  for (const auto& c : p.counters())
    r.counters.push_back(c.value);
  r.counters.push_back(p.bad_frames());
  r.counters.push_back(p.lost_frames());
  return r;
}

/// Parses `data` whole with one parser and in chunks (sizes taken from the bytes themselves)
/// with another; requires identical samples and counters (the Parser contract) and returns
/// the whole-buffer result.
template <class Make>
Parsed parse_two_ways(Make make, std::span<const std::uint8_t> data) {
  auto whole = make();
  std::vector<drivers::protocols::DeviceSample> a;
  whole->feed(data, a);
  auto chunked = make();
  std::vector<drivers::protocols::DeviceSample> b;
  std::size_t i = 0;
  while (i < data.size()) {
    const std::size_t n = std::min<std::size_t>(data.size() - i, 1 + data[i] % 23);
    chunked->feed(data.subspan(i, n), b);
    i += n;
  }
  Parsed ra = collect(*whole, std::move(a));
  Parsed rb = collect(*chunked, std::move(b));
  require(ra.counters == rb.counters, "counters depend on the chunking");
  require(ra.samples.size() == rb.samples.size(), "sample count depends on the chunking");
  for (std::size_t k = 0; k < ra.samples.size(); ++k)
    require(same(ra.samples[k], rb.samples[k]), "samples depend on the chunking");
  return ra;
}

inline bool finite(const drivers::protocols::DeviceSample& s) {
  return fusion::is_finite(s.gyro) && fusion::is_finite(s.accel) &&
         (!s.mag || fusion::is_finite(*s.mag)) && (!s.temp_c || std::isfinite(*s.temp_c));
}

}  // namespace quatd::fuzz
