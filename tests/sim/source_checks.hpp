// SPDX-License-Identifier: MIT
// Helpers for the tests of sources: a counter by name, and the message a URI factory throws.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "quatd/drivers/clock.hpp"
#include "quatd/drivers/source.hpp"
#include "quatd/drivers/source_uri.hpp"

namespace quatd::sim {

inline std::uint64_t counter(const drivers::Source& src, std::string_view name) {
  for (const auto& c : src.counters())
    if (c.name == name) return c.value;
  ADD_FAILURE() << "no counter " << name;
  return 0;
}

/// The drivers::UriError message of `factory(uri, clock)`, or "no error".
template <typename Factory>
std::string uri_error(Factory factory, const std::string& uri) {
  const drivers::ManualClock clock;
  try {
    factory(drivers::SourceUri::parse(uri), clock);
  } catch (const drivers::UriError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace quatd::sim
