// SPDX-License-Identifier: MIT
// The writer formats into one buffer with fmt (shortest round-trip doubles) and hands it to
// write(2) in 256 KiB pieces, so writing costs about as much as reading. The file itself is an
// OutputFile: it appears at its path, complete, only at close().
#include "quatd/recording/writer.hpp"

#include <stdexcept>

#include <fmt/format.h>

namespace quatd::recording {
namespace {
constexpr std::size_t kFlushAt = std::size_t{256} * 1024;
}

Writer::Writer(const std::string& path, const Header& header, std::span<const std::string> inputs)
    : out_(path, inputs), columns_(header.columns.size()) {
  if (columns_ == 0) throw std::invalid_argument("a log needs at least one column");
  buf_.reserve(kFlushAt + 4096);
  auto out = std::back_inserter(buf_);
  for (const auto& c : header.comments)
    fmt::format_to(out, "# {}\n", c);
  for (std::size_t i = 0; i < columns_; ++i) {
    fmt::format_to(out, "{}{}", i ? "," : "", header.columns[i]);
  }
  buf_.push_back('\n');
}

Writer::~Writer() = default;  // without close(), the OutputFile leaves nothing behind

void Writer::separator() {
  if (cells_in_row_ > 0) buf_.push_back(',');
  ++cells_in_row_;
}

void Writer::cell(double value) {
  separator();
  fmt::format_to(std::back_inserter(buf_), "{}", value);
}

void Writer::cell(std::string_view text) {
  separator();
  buf_.insert(buf_.end(), text.begin(), text.end());
}

void Writer::empty_cell() {
  separator();
}

void Writer::end_row() {
  if (cells_in_row_ != columns_) {
    throw std::logic_error(
        fmt::format("{}: row has {} cells, header has {}", out_.path(), cells_in_row_, columns_));
  }
  buf_.push_back('\n');
  cells_in_row_ = 0;
  if (buf_.size() >= kFlushAt) flush();
}

void Writer::flush() {
  if (closed_ || buf_.empty()) return;
  // Clear first: after a failed write the rows are reported lost, not written twice.
  std::vector<char> pending;
  pending.swap(buf_);
  buf_.reserve(kFlushAt + 4096);
  out_.write(std::string_view(pending.data(), pending.size()));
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
