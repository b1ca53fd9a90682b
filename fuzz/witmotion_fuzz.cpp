// SPDX-License-Identifier: MIT
// Fuzzes the WitMotion parser: any bytes give the same samples in any chunking, and every
// sample is finite (values are scaled 16-bit integers, so anything else is a decoding bug).
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_check.hpp"
#include "quatd/drivers/protocols/witmotion.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quatd;
  const auto make = [] { return drivers::protocols::witmotion::make_parser({}); };
  const auto r = fuzz::parse_two_ways(make, std::span(data, size));
  for (const auto& s : r.samples) {
    fuzz::require(fuzz::finite(s), "WitMotion sample is not finite");
    fuzz::require(!s.t_dev_ns, "WitMotion carries no device time");
  }
  return 0;
}
