// SPDX-License-Identifier: MIT
// Writer: writes a log (docs/log-format.md) through a large buffer, one row at a time.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "quatd/recording/output_file.hpp"
#include "quatd/recording/reader.hpp"

namespace quatd::recording {

/// Writes comments, metadata and the header line at construction, then rows cell by cell.
/// Numbers are written in the shortest form that reads back to the same double, fixed from 1e-4
/// to below 1e16 and in exponent form outside (the text of fmt's "{}"). Write errors
/// (a full disk, a closed pipe) throw std::system_error naming the file.
///
/// The file is an OutputFile: it appears at `path`, complete, at close(); a Writer destroyed
/// without close() (an error on the way) leaves nothing behind and the old file untouched.
class Writer {
 public:
  /// `path` "-" writes to standard output. `header.comments` become `# …` lines. Throws
  /// SameFileError when `path` is the same file as one of `inputs`.
  Writer(const std::string& path, const Header& header, std::span<const std::string> inputs = {});
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  void cell(double value);
  /// One cell for each of `values`, as cell(double) writes them, with the buffer's room
  /// checked once for all.
  void cells(std::span<const double> values);
  void cell(std::string_view text);
  void empty_cell();
  /// Ends the row; throws std::logic_error when the row has not as many cells as columns.
  void end_row();
  void flush();
  void close();

  [[nodiscard]] std::size_t columns() const noexcept { return columns_; }

 private:
  void separator();
  /// Room for `n` more bytes in the buffer, flushing it first when they do not fit.
  char* reserve(std::size_t n);
  void append(std::string_view text);

  OutputFile out_;
  bool closed_ = false;
  std::size_t columns_ = 0;
  std::size_t cells_in_row_ = 0;
  // One buffer for the whole run: rows are formatted straight into it and written in blocks.
  std::unique_ptr<char[]> buf_;
  std::size_t size_ = 0;
};

}  // namespace quatd::recording
