// SPDX-License-Identifier: MIT
// Configuration-table helpers: read-modify-write so bits outside a row's masks survive.
#include "quatd/drivers/i2c/register_config.hpp"

namespace quatd::drivers::i2c {

Result<void> apply_setting(RegisterBus& bus, const RegisterSetting& s) {
  auto v = bus.read_u8(s.reg);
  if (!v) return tl::unexpected(v.error());
  return bus.write_u8(s.reg, s.applied_to(*v));
}

Result<bool> check_setting(RegisterBus& bus, const RegisterSetting& s) {
  auto v = bus.read_u8(s.reg);
  if (!v) return tl::unexpected(v.error());
  return s.matches(*v);
}

Result<void> apply_table(RegisterBus& bus, std::span<const RegisterSetting> table) {
  for (const auto& s : table) {
    if (auto r = apply_setting(bus, s); !r) return r;
  }
  return {};
}

Result<std::size_t> verify_table(RegisterBus& bus, std::span<const RegisterSetting> table) {
  std::size_t bad = 0;
  for (const auto& s : table) {
    auto ok = check_setting(bus, s);
    if (!ok) return tl::unexpected(ok.error());
    if (!*ok) ++bad;
  }
  return bad;
}

}  // namespace quatd::drivers::i2c
