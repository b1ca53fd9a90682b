// SPDX-License-Identifier: MIT
// Result<T>: the hot-path error channel (docs/contributing.md §8). tl::expected today; the alias
// lets std::expected replace it once the toolchain has it.
#pragma once

#include <cerrno>
#include <system_error>

#include <tl/expected.hpp>

namespace quatd::drivers {

template <class T>
using Result = tl::expected<T, std::error_code>;

inline tl::unexpected<std::error_code> error(std::errc e) {
  return tl::unexpected(std::make_error_code(e));
}
/// The current errno as an error (call right after the failing system call).
inline tl::unexpected<std::error_code> errno_error() {
  return tl::unexpected(std::error_code(errno, std::generic_category()));
}

}  // namespace quatd::drivers
