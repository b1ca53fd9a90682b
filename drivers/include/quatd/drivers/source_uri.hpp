// SPDX-License-Identifier: MIT
// SourceUri: "scheme:path?key=value&key=value" (docs/configuration.md), parsed and checked.
#pragma once

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace quatd::drivers {

/// A bad URI or option value; the message names the part that is wrong.
class UriError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct SourceUri {
  std::string scheme;                          ///< "replay", "serial", "i2c", "sim"
  std::string path;                            ///< may be empty ("sim:?motion=static")
  std::map<std::string, std::string> options;  ///< decoded query options

  /// Throws UriError ("source URI 'x': ...") for a missing scheme, an empty or repeated key.
  static SourceUri parse(std::string_view text);

  /// The typed option, or `fallback` when absent; throws UriError naming the key when present
  /// but malformed or out of [min, max].
  [[nodiscard]] double number(const std::string& key, double fallback, double min,
                              double max) const;
  [[nodiscard]] long integer(const std::string& key, long fallback, long min, long max) const;
  [[nodiscard]] bool flag(const std::string& key, bool fallback) const;
  [[nodiscard]] std::string text(const std::string& key, const std::string& fallback) const;
  /// Throws UriError for keys not in `known` (a typo must not be silently ignored).
  void check_known(std::initializer_list<std::string_view> known) const;

  std::string original;
};

}  // namespace quatd::drivers
