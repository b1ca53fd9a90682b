// SPDX-License-Identifier: MIT
// The writer formats into one buffer with fmt (shortest round-trip doubles) and hands it to
// write(2) in 256 KiB pieces, so writing costs about as much as reading.
#include "quatd/recording/writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

namespace quatd::recording {
namespace {
constexpr std::size_t kFlushAt = std::size_t{256} * 1024;
}

Writer::Writer(const std::string& path, const Header& header)
    : path_(path == "-" ? "<stdout>" : path), columns_(header.columns.size()) {
  if (columns_ == 0) throw std::invalid_argument("a log needs at least one column");
  if (path == "-") {
    fd_ = UniqueFd(STDOUT_FILENO, false);
  } else {
    fd_ = UniqueFd(::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644), true);
    if (fd_.get() < 0) {
      throw std::system_error(errno, std::generic_category(), "cannot create " + path);
    }
  }
  buf_.reserve(kFlushAt + 4096);
  auto out = std::back_inserter(buf_);
  for (const auto& c : header.comments)
    fmt::format_to(out, "# {}\n", c);
  for (std::size_t i = 0; i < columns_; ++i) {
    fmt::format_to(out, "{}{}", i ? "," : "", header.columns[i]);
  }
  buf_.push_back('\n');
}

Writer::~Writer() {
  try {
    close();
  } catch (const std::exception&) {  // NOLINT(bugprone-empty-catch): documented, see close()
  }
}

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
        fmt::format("{}: row has {} cells, header has {}", path_, cells_in_row_, columns_));
  }
  buf_.push_back('\n');
  cells_in_row_ = 0;
  if (buf_.size() >= kFlushAt) flush();
}

void Writer::write_all(const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd_.get(), data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::system_error(errno, std::generic_category(), "cannot write " + path_);
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

void Writer::flush() {
  if (fd_.get() < 0 || buf_.empty()) return;
  // Clear first: after a failed write the rows are reported lost, not written twice.
  std::vector<char> pending;
  pending.swap(buf_);
  buf_.reserve(kFlushAt + 4096);
  write_all(pending.data(), pending.size());
}

void Writer::close() {
  if (fd_.get() < 0) return;
  try {
    flush();
  } catch (...) {
    fd_.reset();
    throw;
  }
  // close() reports delayed write errors (NFS, some disks): they are errors of this file.
  if (fd_.reset() != 0) {
    throw std::system_error(errno, std::generic_category(), "cannot close " + path_);
  }
}

}  // namespace quatd::recording
