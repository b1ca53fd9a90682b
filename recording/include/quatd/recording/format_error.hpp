// SPDX-License-Identifier: MIT
// FormatError: a malformed recording, with the place it was found.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

namespace quatd::recording {

/// Thrown for anything malformed in a log: the message names file, line and (1-based) column,
/// e.g. "log.csv:12: column 3 (gy): not a number: 'abc'".
class FormatError : public std::runtime_error {
 public:
  FormatError(const std::string& file, std::size_t line, std::size_t column,
              const std::string& what);
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] std::size_t line() const noexcept { return line_; }
  [[nodiscard]] std::size_t column() const noexcept { return column_; }  ///< 0: the whole line

 private:
  std::string file_;
  std::size_t line_;
  std::size_t column_;
};

}  // namespace quatd::recording
