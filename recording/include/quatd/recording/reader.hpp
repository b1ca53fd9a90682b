// SPDX-License-Identifier: MIT
// Reader: streams a recorded log (docs/log-format.md) row by row in constant memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "quatd/recording/format_error.hpp"
#include "quatd/recording/unique_fd.hpp"

namespace quatd::recording {

/// Everything before the first data row: comments, `# key=value` metadata and the column names.
struct Header {
  std::vector<std::string> columns;
  std::vector<std::pair<std::string, std::string>> metadata;  ///< in file order
  std::vector<std::string> comments;  ///< every comment line before the header, without '#'

  [[nodiscard]] std::optional<std::size_t> index(std::string_view column) const;
  [[nodiscard]] std::optional<std::string> meta(std::string_view key) const;
};

/// True for the columns docs/log-format.md defines as numbers (t, g*, a*, m*, q*, temp, movement).
bool is_numeric_column(std::string_view name);

/// One data row; a view into the reader's buffer, valid until the next call of next().
class Row {
 public:
  [[nodiscard]] std::size_t line() const noexcept { return line_; }
  [[nodiscard]] std::size_t size() const noexcept { return begin_.size(); }
  /// False for an empty cell ("not measured in this sample").
  [[nodiscard]] bool has(std::size_t col) const noexcept { return present_[col] != 0; }
  /// The numeric value of a numeric column; NaN when the cell is empty.
  [[nodiscard]] double value(std::size_t col) const noexcept { return values_[col]; }
  /// The cell's text exactly as in the file (after trimming blanks).
  [[nodiscard]] std::string_view text(std::size_t col) const noexcept {
    return {data_ + begin_[col], end_[col] - begin_[col]};
  }

 private:
  friend class Reader;
  const char* data_ = nullptr;
  std::size_t line_ = 0;
  std::vector<std::uint32_t> begin_;
  std::vector<std::uint32_t> end_;
  std::vector<double> values_;
  std::vector<char> present_;
};

struct ReaderOptions {
  /// Require t, gx, gy, gz, ax, ay, az (every IMU log has them).
  bool require_imu_columns = true;
  /// Reject a row whose t is smaller than the previous row's.
  bool check_time_order = true;
};

/// Reads a log from a file, or from standard input when the path is "-".
/// Every malformed thing throws FormatError naming the file, line and column; I/O errors throw
/// std::system_error. Nothing is ever skipped silently.
class Reader {
 public:
  explicit Reader(const std::string& path, ReaderOptions options = {});
  Reader(Reader&&) noexcept = default;
  Reader& operator=(Reader&&) = delete;
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  [[nodiscard]] const Header& header() const noexcept { return header_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

  /// The next data row, or nullptr at the end of the file.
  const Row* next();

 private:
  bool read_line(std::string_view& line);
  void parse_header();
  void parse_row(std::string_view line);
  [[noreturn]] void fail(std::size_t column, const std::string& what) const;

  std::string path_;
  ReaderOptions options_;
  UniqueFd fd_;  // an RAII member, so that a constructor that throws still closes it
  bool eof_ = false;
  std::unique_ptr<char[]> buf_;
  std::size_t capacity_ = 0;
  std::size_t begin_ = 0;  // first unconsumed byte
  std::size_t end_ = 0;    // one past the last valid byte
  std::size_t line_no_ = 0;
  Header header_;
  std::vector<char> numeric_;
  std::optional<std::size_t> t_col_;
  double last_t_ = 0.0;
  bool have_last_t_ = false;
  Row row_;
};

}  // namespace quatd::recording
