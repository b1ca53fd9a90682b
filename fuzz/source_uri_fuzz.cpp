// SPDX-License-Identifier: MIT
// Fuzzes the source URI parser and its typed option getters: any text gives a SourceUri or a
// UriError; a parsed URI keeps its text, and every option read as a number, an integer or a
// flag either yields an in-range value or a UriError.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_check.hpp"
#include "quatd/drivers/source_uri.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quatd;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  drivers::SourceUri uri;
  try {
    uri = drivers::SourceUri::parse(text);
  } catch (const drivers::UriError&) {
    return 0;
  }
  fuzz::require(!uri.scheme.empty(), "a parsed URI without a scheme");
  for (const auto& [key, value] : uri.options) {
    fuzz::require(!key.empty(), "an empty option key");
    try {
      const double v = uri.number(key, 0.0, -1e6, 1e6);
      fuzz::require(std::isfinite(v) && v >= -1e6 && v <= 1e6, "number out of range");
    } catch (const drivers::UriError&) {
    }
    try {
      const long v = uri.integer(key, 0, -1000, 1000);
      fuzz::require(v >= -1000 && v <= 1000, "integer out of range");
    } catch (const drivers::UriError&) {
    }
    try {
      (void)uri.flag(key, false);
    } catch (const drivers::UriError&) {
    }
    fuzz::require(uri.text(key, "") == value, "text() differs from the decoded option");
  }
  try {
    uri.check_known({"rate", "speed"});
  } catch (const drivers::UriError&) {
  }
  return 0;
}
