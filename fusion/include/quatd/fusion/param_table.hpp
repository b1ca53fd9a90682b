// SPDX-License-Identifier: MIT
// Every tunable of Params by name, with the range a user may set it in: one table that the
// daemon's [filter] keys, `quatctl fuse --filter KEY=VALUE` and the documentation check read,
// so that a parameter added to Params is settable everywhere by adding one row.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "quatd/fusion/filter.hpp"

namespace quatd::fusion {

struct ParamSpec {
  std::string_view key;              ///< the [filter] key, e.g. "tau_acc_s"
  double Params::*number = nullptr;  ///< a number ...
  bool Params::*flag = nullptr;      ///< ... or a flag
  double min = 0.0;                  ///< a number's range, inclusive
  double max = 0.0;
};

/// Every parameter, in Params' order.
[[nodiscard]] std::span<const ParamSpec> param_specs() noexcept;
/// The row of `key`, or nullptr.
[[nodiscard]] const ParamSpec* find_param(std::string_view key) noexcept;
/// Sets `key` from its text (a number, or true/false for a flag) in `p`; nullopt when done,
/// else what is wrong, naming the key and the accepted values.
[[nodiscard]] std::optional<std::string> set_param(Params& p, std::string_view key,
                                                   std::string_view value);

}  // namespace quatd::fusion
