// SPDX-License-Identifier: MIT
// Fuzzes the CSV line protocol parser: any bytes give the same samples in any chunking, and
// every emitted sample is finite (the parser rejects "nan" and "inf" fields).
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_check.hpp"
#include "quatd/drivers/protocols/imu_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quatd;
  const auto make = [] { return drivers::protocols::imu_csv::make_parser({}); };
  const auto r = fuzz::parse_two_ways(make, std::span(data, size));
  for (const auto& s : r.samples)
    fuzz::require(fuzz::finite(s), "CSV sample is not finite");
  return 0;
}
