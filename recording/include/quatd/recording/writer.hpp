// SPDX-License-Identifier: MIT
// Writer: writes a log (docs/log-format.md) through a large buffer, one row at a time.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "quatd/recording/reader.hpp"
#include "quatd/recording/unique_fd.hpp"

namespace quatd::recording {

/// Writes comments, metadata and the header line at construction, then rows cell by cell.
/// Numbers are written in the shortest form that reads back to the same double. Write errors
/// (a full disk, a closed pipe) throw std::system_error naming the file.
class Writer {
 public:
  /// `path` "-" writes to standard output. `header.comments` become `# …` lines.
  Writer(const std::string& path, const Header& header);
  ~Writer();  ///< flushes; an error there is lost, so call close() to see it
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  void cell(double value);
  void cell(std::string_view text);
  void empty_cell();
  /// Ends the row; throws std::logic_error when the row has not as many cells as columns.
  void end_row();
  void flush();
  void close();

  [[nodiscard]] std::size_t columns() const noexcept { return columns_; }

 private:
  void separator();
  void write_all(const char* data, std::size_t size);

  std::string path_;
  UniqueFd fd_;
  std::size_t columns_ = 0;
  std::size_t cells_in_row_ = 0;
  std::vector<char> buf_;
};

}  // namespace quatd::recording
