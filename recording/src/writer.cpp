// SPDX-License-Identifier: MIT
// The writer formats straight into one buffer that lives as long as it does (std::to_chars:
// shortest round-trip doubles, no allocation) and hands it to write(2) in 256 KiB pieces, so
// writing costs about as much as reading. The file itself is an OutputFile: it appears at its
// path, complete, only at close().
#include "quatd/recording/writer.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

namespace quatd::recording {
namespace {

constexpr std::size_t kFlushAt = std::size_t{256} * 1024;
// Room past kFlushAt for the row that crosses it; a longer text cell flushes first.
constexpr std::size_t kCapacity = kFlushAt + 4096;
// The longest shortest round-trip double, "-2.2250738585072014e-308", is 24 characters.
constexpr std::size_t kMaxDouble = 32;

/// Shortest round-trip text of `v` in fmt's "{}" notation: fixed for 1e-4 <= |v| < 1e16 (and
/// for 0, inf and nan), exponent form otherwise, so that the logs read the same as before
/// std::to_chars wrote them. A double below 1e-4 has no shortest form of 1e-4 or more (that
/// would round to 1e-4 itself), so comparing the value decides as fmt's digit count does.
char* format_shortest(char* first, char* last, double v) {
  const double a = std::fabs(v);
  const bool fixed = a == 0.0 || !std::isfinite(a) || (a >= 1e-4 && a < 1e16);
  return std::to_chars(first, last, v,
                       fixed ? std::chars_format::fixed : std::chars_format::scientific)
      .ptr;
}

}  // namespace

Writer::Writer(const std::string& path, const Header& header, std::span<const std::string> inputs)
    : out_(path, inputs), columns_(header.columns.size()), buf_(new char[kCapacity]) {
  if (columns_ == 0) throw std::invalid_argument("a log needs at least one column");
  for (const auto& c : header.comments)
    append(fmt::format("# {}\n", c));
  for (std::size_t i = 0; i < columns_; ++i) {
    if (i) append(",");
    append(header.columns[i]);
  }
  append("\n");
}

Writer::~Writer() = default;  // without close(), the OutputFile leaves nothing behind

char* Writer::reserve(std::size_t n) {
  // flush() does nothing once closed, so the buffer could not take the bytes.
  if (closed_) throw std::logic_error(out_.path() + ": written after close()");
  if (n > kCapacity - size_) flush();
  return buf_.get() + size_;
}

void Writer::append(std::string_view text) {
  if (text.size() > kCapacity) {
    reserve(kCapacity);  // writes out what is buffered, so that the order stays
    out_.write(text);
    return;
  }
  std::memcpy(reserve(text.size()), text.data(), text.size());
  size_ += text.size();
}

void Writer::separator() {
  if (cells_in_row_ > 0) {
    *reserve(1) = ',';
    ++size_;
  }
  ++cells_in_row_;
}

void Writer::cell(double value) {
  separator();
  char* first = reserve(kMaxDouble);
  size_ += static_cast<std::size_t>(format_shortest(first, first + kMaxDouble, value) - first);
}

void Writer::cell(std::string_view text) {
  separator();
  append(text);
}

void Writer::empty_cell() {
  separator();
}

void Writer::end_row() {
  if (cells_in_row_ != columns_) {
    throw std::logic_error(
        fmt::format("{}: row has {} cells, header has {}", out_.path(), cells_in_row_, columns_));
  }
  *reserve(1) = '\n';
  ++size_;
  cells_in_row_ = 0;
  if (size_ >= kFlushAt) flush();
}

void Writer::flush() {
  if (closed_ || size_ == 0) return;
  // Emptied first: after a failed write the rows are reported lost, not written twice.
  const std::size_t n = std::exchange(size_, 0);
  out_.write(std::string_view(buf_.get(), n));
}

void Writer::close() {
  if (closed_) return;
  try {
    flush();
  } catch (...) {
    closed_ = true;  // the rows are lost; the OutputFile removes its temporary file
    throw;
  }
  closed_ = true;
  out_.commit();
}

}  // namespace quatd::recording
