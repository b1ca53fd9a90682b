// SPDX-License-Identifier: MIT
// Reader: streams a recorded log (docs/log-format.md) row by row in constant memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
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

/// True for the columns docs/log-format.md defines as numbers (t, g*, a*, m*, q*, temp, movement,
/// speed).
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
  /// Never wait in read() (for a FIFO or a device): the file is opened O_NONBLOCK, and when no
  /// byte is there yet, read_header() and next() throw WouldBlock; call them again once the
  /// descriptor (fd()) is readable and the reader goes on where it was. The constructor then
  /// reads the header only as far as the data allows (has_header()).
  bool nonblocking = false;
};

/// Thrown by a nonblocking Reader when it needs bytes that have not arrived yet.
class WouldBlock : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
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

  /// Complete once has_header() (always, after construction, for a blocking reader).
  [[nodiscard]] const Header& header() const noexcept { return header_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] bool has_header() const noexcept { return have_header_; }
  /// Reads the rest of the header (nonblocking readers; a no-op once it is there).
  void read_header();
  /// The descriptor being read, to wait on.
  [[nodiscard]] int fd() const noexcept { return fd_.get(); }

  /// The next data row, or nullptr at the end of the file. A data row must end with '\n': a
  /// last line without one is a log cut short (a writer that stopped mid-row, `…,9.`) and is a
  /// FormatError, whatever it holds.
  const Row* next();

 private:
  bool read_line(std::string_view& line);
  [[nodiscard]] bool readable() const;
  void parse_header();
  void parse_row(std::string_view line);
  /// Cell `c` when it is a number of the common form (detail::parse_short_decimal), with blanks
  /// or a '+' around it, followed by its comma (or the end of the line for the last cell): one
  /// pass over its text. Returns where the comma (or the end) is, or nullptr having changed
  /// nothing.
  const char* read_short_number(const char* p, const char* line_end, bool last, std::size_t c);
  /// Cell `c` of any form from `pos`, every error reported; moves `pos` past its comma.
  void read_cell(std::string_view line, std::size_t& pos, std::size_t c);
  [[noreturn]] void fail(std::size_t column, const std::string& what) const;

  std::string path_;
  ReaderOptions options_;
  UniqueFd fd_;  // an RAII member, so that a constructor that throws still closes it
  bool eof_ = false;
  bool unterminated_ = false;  // the line last read ended at the end of the file, not at '\n'
  bool have_header_ = false;
  std::unique_ptr<char[]> buf_;  // capacity_ bytes and the number reader's padding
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
