// SPDX-License-Identifier: MIT
// Feeds a parser in various chunkings so that tests can require identical results.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "quatd/drivers/protocols/protocol.hpp"

namespace quatd::testing {

using Bytes = std::vector<std::uint8_t>;

struct ParseResult {
  std::vector<drivers::protocols::DeviceSample> samples;
  std::vector<std::pair<std::string, std::uint64_t>> counters;
  std::uint64_t bad_frames = 0;
  std::uint64_t lost_frames = 0;

  [[nodiscard]] std::uint64_t counter(const std::string& name) const {
    for (const auto& [n, v] : counters) {
      if (n == name) return v;
    }
    return ~std::uint64_t{0};  // a missing counter never equals an expected count
  }
  friend bool operator==(const ParseResult&, const ParseResult&) = default;
};

/// chunk == 0: random chunk sizes 1..64 (seeded); otherwise fixed-size chunks.
inline ParseResult parse(drivers::protocols::Parser& p, const Bytes& bytes, std::size_t chunk,
                         unsigned seed = 1) {
  ParseResult r;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> size(1, 64);
  std::size_t i = 0;
  while (i < bytes.size()) {
    const std::size_t n = std::min(bytes.size() - i, chunk ? chunk : size(rng));
    p.feed(std::span<const std::uint8_t>(bytes.data() + i, n), r.samples);
    i += n;
  }
  for (const auto& c : p.counters())
    r.counters.emplace_back(std::string(c.name), c.value);
  r.bad_frames = p.bad_frames();
  r.lost_frames = p.lost_frames();
  return r;
}

/// Parses `bytes` whole, byte by byte and in random chunks with fresh parsers from `make`;
/// returns the whole-buffer result after checking (with gtest) that the others equal it.
template <class Make>
ParseResult parse_every_way(Make make, const Bytes& bytes) {
  auto whole = make();
  ParseResult r = parse(*whole, bytes, bytes.size() ? bytes.size() : 1);
  auto single = make();
  EXPECT_EQ(parse(*single, bytes, 1), r) << "byte-by-byte feeding differs";
  for (unsigned seed = 1; seed <= 5; ++seed) {
    auto random = make();
    EXPECT_EQ(parse(*random, bytes, 0, seed), r) << "random chunking differs (seed " << seed << ")";
  }
  return r;
}

inline void append(Bytes& out, std::span<const std::uint8_t> b) {
  out.insert(out.end(), b.begin(), b.end());
}

}  // namespace quatd::testing
