// SPDX-License-Identifier: MIT
// The writer formats straight into one buffer that lives as long as it does (shortest
// round-trip doubles, shortest_double.hpp; no allocation) and hands it to write(2) in 256 KiB
// pieces, so writing costs about as much as reading. The file itself is an OutputFile: it appears
// at its path, complete, only at close().
#include "quatd/recording/writer.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "shortest_double.hpp"

namespace quatd::recording {
namespace {

constexpr std::size_t kFlushAt = std::size_t{256} * 1024;
// Room past kFlushAt for the row that crosses it; a longer text cell flushes first.
constexpr std::size_t kCapacity = kFlushAt + 4096;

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
  cells(std::span(&value, 1));
}

void Writer::cells(std::span<const double> values) {
  // A row's worth at a time, so that the room asked for always fits the buffer.
  constexpr std::size_t kAtOnce = 64;
  static_assert(kAtOnce * (detail::kShortestRoom + 1) <= kCapacity);
  while (!values.empty()) {
    const auto part = values.first(std::min(values.size(), kAtOnce));
    char* const first = reserve(part.size() * (detail::kShortestRoom + 1));
    char* p = first;
    for (const double v : part) {
      if (cells_in_row_++ > 0) *p++ = ',';
      p = detail::write_shortest(p, v);
    }
    size_ += static_cast<std::size_t>(p - first);
    values = values.subspan(part.size());
  }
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
