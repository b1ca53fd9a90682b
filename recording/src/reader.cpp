// SPDX-License-Identifier: MIT
// The log reader reads the file in large blocks with read(2) and parses each line in place:
// no per-row allocation. A number of the usual form that runs right up to its comma is read in
// the same pass that finds the comma (fast_decimal.hpp, eight digits at a time; the buffer has
// padding past its end for that); one with blanks or a '+' around it takes a second such pass;
// any other cell is cut at its comma, trimmed and read with std::from_chars (exact and
// locale-free), which also reports what is wrong with it. A line that does not fit the buffer
// grows it up to kMaxLine.
#include "quatd/recording/reader.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <system_error>

#include <fmt/format.h>

#include "fast_decimal.hpp"

namespace quatd::recording {
namespace {

// Small enough that a block read() writes into the cache is still there when it is parsed
// (a 1 MiB block, this machine's whole L2, was not); a read() per 900 rows costs nothing.
constexpr std::size_t kBlock = 128 << 10;
constexpr std::size_t kMaxLine = 16 << 20;
// Bytes past the buffer's capacity that the number reader may read (fast_decimal.hpp). Every
// buffer is value-initialised, so that what it reads there is never uninitialised memory.
constexpr std::size_t kPadding = detail::kShortDecimalPadding;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

std::string printable(std::string_view s) {
  std::string out;
  for (const char c : s.substr(0, 40)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u < 0x20 || u == 0x7f) ? '?' : c;
  }
  if (s.size() > 40) out += "...";
  return out;
}

}  // namespace

FormatError::FormatError(const std::string& file, std::size_t line, std::size_t column,
                         const std::string& what)
    : std::runtime_error(column ? fmt::format("{}:{}: column {}: {}", file, line, column, what)
                                : fmt::format("{}:{}: {}", file, line, what)),
      file_(file),
      line_(line),
      column_(column) {}

std::optional<std::size_t> Header::index(std::string_view column) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == column) return i;
  }
  return std::nullopt;
}

std::optional<std::string> Header::meta(std::string_view key) const {
  for (const auto& [k, v] : metadata) {
    if (k == key) return v;
  }
  return std::nullopt;
}

bool is_numeric_column(std::string_view n) {
  static constexpr std::string_view kNumeric[] = {"t",  "gx", "gy",   "gz",       "ax",   "ay",
                                                  "az", "mx", "my",   "mz",       "qw",   "qx",
                                                  "qy", "qz", "temp", "movement", "speed"};
  for (const auto k : kNumeric) {
    if (n == k) return true;
  }
  return false;
}

Reader::Reader(const std::string& path, ReaderOptions options)
    : path_(path == "-" ? "<stdin>" : path),
      options_(options),
      buf_(std::make_unique<char[]>(kBlock + kPadding)),
      capacity_(kBlock) {
  if (path == "-") {
    fd_ = UniqueFd(STDIN_FILENO, false);
  } else {
    const int flags = O_RDONLY | O_CLOEXEC | (options_.nonblocking ? O_NONBLOCK | O_NOCTTY : 0);
    fd_ = UniqueFd(::open(path.c_str(), flags), true);
    if (fd_.get() < 0) {
      throw std::system_error(errno, std::generic_category(), "cannot open " + path);
    }
  }
  try {
    read_header();
  } catch (const WouldBlock&) {  // NOLINT(bugprone-empty-catch): the header comes later
  }
}

bool Reader::readable() const {
  // A FIFO that no writer has opened yet reads end-of-file even with O_NONBLOCK; poll() tells
  // it from the end of the data (POLLHUP comes only once a writer has closed).
  pollfd p{fd_.get(), POLLIN, 0};
  return ::poll(&p, 1, 0) != 0;
}

void Reader::read_header() {
  if (have_header_) return;
  parse_header();
  have_header_ = true;
}

void Reader::fail(std::size_t column, const std::string& what) const {
  throw FormatError(path_, line_no_, column, what);
}

bool Reader::read_line(std::string_view& line) {
  for (;;) {
    const char* start = buf_.get() + begin_;
    const auto* nl = static_cast<const char*>(std::memchr(start, '\n', end_ - begin_));
    if (nl) {
      line = std::string_view(start, static_cast<std::size_t>(nl - start));
      begin_ += line.size() + 1;
      ++line_no_;
      unterminated_ = false;
      return true;
    }
    if (eof_) {
      if (begin_ == end_) return false;
      line = std::string_view(start, end_ - begin_);  // last line without a newline
      begin_ = end_;
      ++line_no_;
      unterminated_ = true;
      return true;
    }
    // Move the partial line to the front, grow if it fills the buffer, then read more.
    const std::size_t partial = end_ - begin_;
    if (begin_ > 0) {
      std::memmove(buf_.get(), start, partial);
      begin_ = 0;
      end_ = partial;
    }
    if (end_ == capacity_) {
      if (capacity_ >= kMaxLine) {
        ++line_no_;
        fail(0, fmt::format("line longer than {} bytes", kMaxLine));
      }
      auto bigger = std::make_unique<char[]>(capacity_ * 2 + kPadding);
      std::memcpy(bigger.get(), buf_.get(), end_);
      buf_ = std::move(bigger);
      capacity_ *= 2;
    }
    if (options_.nonblocking && !readable()) throw WouldBlock(path_ + ": no data yet");
    const ssize_t n = ::read(fd_.get(), buf_.get() + end_, capacity_ - end_);
    if (n < 0) {
      if (errno == EINTR) continue;
      // Nothing is consumed yet: the partial line stays at the front for the next call.
      if (errno == EAGAIN || errno == EWOULDBLOCK) throw WouldBlock(path_ + ": no data yet");
      throw std::system_error(errno, std::generic_category(), "cannot read " + path_);
    }
    if (n == 0) eof_ = true;
    end_ += static_cast<std::size_t>(n);
  }
}

void Reader::parse_header() {
  std::string_view line;
  for (;;) {
    if (!read_line(line)) {
      fail(0, "no header line (expected column names such as t,gx,gy,gz,ax,ay,az)");
    }
    if (line_no_ == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    line = trim(line);
    if (line.empty()) continue;
    if (line.front() != '#') break;
    std::string_view body = trim(line.substr(1));
    header_.comments.emplace_back(body);
    const auto eq = body.find('=');
    if (eq != std::string_view::npos && eq > 0 && body.substr(0, eq).find(' ') == body.npos) {
      header_.metadata.emplace_back(std::string(body.substr(0, eq)),
                                    std::string(trim(body.substr(eq + 1))));
    }
  }
  std::size_t col = 1;
  for (std::size_t pos = 0;; ++col) {
    const auto comma = line.find(',', pos);
    const std::string_view name = trim(line.substr(pos, comma - pos));
    if (name.empty()) fail(col, "empty column name in header");
    if (header_.index(name)) fail(col, fmt::format("duplicate column '{}'", printable(name)));
    header_.columns.emplace_back(name);
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  if (options_.require_imu_columns) {
    for (const char* req : {"t", "gx", "gy", "gz", "ax", "ay", "az"}) {
      if (!header_.index(req)) {
        fail(0, fmt::format("header has no '{}' column (required: t,gx,gy,gz,ax,ay,az)", req));
      }
    }
  }
  numeric_.resize(header_.columns.size());
  for (std::size_t i = 0; i < numeric_.size(); ++i) {
    numeric_[i] = is_numeric_column(header_.columns[i]) ? 1 : 0;
  }
  t_col_ = header_.index("t");
  const std::size_t n = header_.columns.size();
  row_.begin_.resize(n);
  row_.end_.resize(n);
  row_.values_.resize(n);
  row_.present_.resize(n);
}

const Row* Reader::next() {
  read_header();
  std::string_view line;
  for (;;) {
    if (!read_line(line)) return nullptr;
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    // Any prefix of a row can look valid ("…,9." of "…,9.81"), so a row is complete only
    // with its newline.
    if (unterminated_) {
      fail(0, "the last line has no newline: the log is cut short (a row must end with '\\n')");
    }
    parse_row(line);
    return &row_;
  }
}

const char* Reader::read_short_number(const char* p, const char* line_end, bool last,
                                      std::size_t c) {
  while (p != line_end && (*p == ' ' || *p == '\t'))
    ++p;
  const char* first = p != line_end && *p == '+' ? p + 1 : p;
  double v = 0.0;
  const char* number_end = detail::parse_short_decimal(first, v);
  if (!number_end) return nullptr;
  const char* s = number_end;
  while (s != line_end && (*s == ' ' || *s == '\t' || *s == '\r'))
    ++s;
  // Anything else after the number, or a cell count that does not fit, is read_cell's to
  // report.
  if (last ? s != line_end : (s == line_end || *s != ',')) return nullptr;
  const char* base = buf_.get();
  row_.begin_[c] = static_cast<std::uint32_t>(p - base);
  row_.end_[c] = static_cast<std::uint32_t>(number_end - base);
  row_.present_[c] = 1;
  row_.values_[c] = v;
  return s;
}

void Reader::read_cell(std::string_view line, std::size_t& pos, std::size_t c) {
  const char* base = buf_.get();
  const std::size_t ncols = header_.columns.size();
  std::size_t comma = line.find(',', pos);
  if (comma == std::string_view::npos) {
    if (c + 1 < ncols) {
      fail(0, fmt::format("{} cells, the header names {} columns", c + 1, ncols));
    }
    comma = line.size();
  } else if (c + 1 == ncols) {
    fail(0, fmt::format("more cells than the {} columns of the header", ncols));
  }
  const std::string_view cell = trim(line.substr(pos, comma - pos));
  row_.begin_[c] = static_cast<std::uint32_t>(cell.data() - base);
  row_.end_[c] = static_cast<std::uint32_t>(cell.data() + cell.size() - base);
  row_.present_[c] = cell.empty() ? 0 : 1;
  double v = std::nan("");
  if (numeric_[c] && !cell.empty()) {
    const char* first = cell.data();
    const char* last = first + cell.size();
    if (*first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, v);
    if (ec != std::errc() || ptr != last) {
      fail(c + 1, fmt::format("({}) not a number: '{}'", header_.columns[c], printable(cell)));
    }
  }
  row_.values_[c] = v;
  pos = comma + 1;
}

void Reader::parse_row(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  const char* base = buf_.get();
  const std::size_t ncols = header_.columns.size();
  row_.data_ = base;
  row_.line_ = line_no_;
  const char* const line_end = line.data() + line.size();
  // The row's arrays, held here: the compiler cannot know that a store to present_ (a char)
  // leaves the vectors' pointers alone, and would load them again for every cell.
  std::uint32_t* const begin = row_.begin_.data();
  std::uint32_t* const end = row_.end_.data();
  double* const values = row_.values_.data();
  char* const present = row_.present_.data();
  const char* const numeric = numeric_.data();
  std::size_t pos = 0;
  for (std::size_t c = 0; c < ncols; ++c) {
    if (numeric[c]) {
      // The usual cell: a plain number right up to its comma (or to the end of the line for
      // the last one), read in place; the line ends with '\n' (a row without one is refused
      // before it is parsed) and the buffer's padding follows it.
      const char* const cell = line.data() + pos;
      double v = 0.0;
      const char* const e = detail::parse_short_decimal(cell, v);
      if (e && (c + 1 == ncols ? e == line_end : e != line_end && *e == ',')) {
        begin[c] = static_cast<std::uint32_t>(cell - base);
        end[c] = static_cast<std::uint32_t>(e - base);
        present[c] = 1;
        values[c] = v;
        pos = static_cast<std::size_t>(e - line.data()) + 1;
        continue;
      }
      // Blanks around it, a '+': the same number, found more slowly.
      if (const char* after = read_short_number(cell, line_end, c + 1 == ncols, c)) {
        pos = static_cast<std::size_t>(after - line.data()) + 1;
        continue;
      }
    }
    read_cell(line, pos, c);
  }
  if (t_col_) {
    const std::size_t tc = *t_col_;
    if (!row_.present_[tc]) fail(tc + 1, "(t) empty sample time");
    const double t = row_.values_[tc];
    if (!std::isfinite(t)) fail(tc + 1, "(t) sample time is not finite");
    if (options_.check_time_order && have_last_t_ && t < last_t_) {
      fail(tc + 1, fmt::format("(t) time goes backwards: {} after {}", t, last_t_));
    }
    last_t_ = t;
    have_last_t_ = true;
  }
}

}  // namespace quatd::recording
