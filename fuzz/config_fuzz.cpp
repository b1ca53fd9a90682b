// SPDX-License-Identifier: MIT
// Fuzzes the daemon's TOML configuration loader: any text gives a Config or a ConfigError
// (whose message names what was wrong), never another exception, a crash or a hang.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_check.hpp"
#include "quatd/daemon/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quatd;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const daemon::Config c = daemon::parse_config(text, "fuzz.toml");
    try {
      daemon::validate(c);
    } catch (const daemon::ConfigError& e) {
      fuzz::require(*e.what() != '\0', "validation error without a message");
    }
  } catch (const daemon::ConfigError& e) {
    fuzz::require(*e.what() != '\0', "config error without a message");
  }
  return 0;
}
