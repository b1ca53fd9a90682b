// SPDX-License-Identifier: MIT
#include "quatd/recording/writer.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "quatd/recording/reader.hpp"
#include "temp_file.hpp"

namespace quatd::recording {
namespace {

using quatd::testing::read_file;
using quatd::testing::TempDir;

TEST(LogWriter, WritesCommentsHeaderAndRows) {
  TempDir dir;
  Header h;
  h.comments = {"source=test", "rate_hz=100"};
  h.columns = {"t", "qw", "note"};
  const std::string path = dir.file("out.csv");
  {
    Writer w(path, h);
    w.cell(0.25);
    w.cell(1.0);
    w.cell("hello");
    w.end_row();
    w.cell(0.5);
    w.empty_cell();
    w.empty_cell();
    w.end_row();
    w.close();
  }
  EXPECT_EQ(read_file(path), "# source=test\n# rate_hz=100\nt,qw,note\n0.25,1,hello\n0.5,,\n");
}

TEST(LogWriter, DoublesRoundTripExactly) {
  TempDir dir;
  Header h;
  h.columns = {"t", "gx", "gy", "gz", "ax", "ay", "az"};
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  std::vector<double> values;
  const std::string path = dir.file("rt.csv");
  {
    Writer w(path, h);
    for (int i = 0; i < 10000; ++i) {
      w.cell(i * 0.0035);
      for (int c = 1; c < 7; ++c) {
        values.push_back(u(rng) * std::pow(10.0, static_cast<double>(i % 40) - 20.0));
        w.cell(values.back());
      }
      w.end_row();
    }
    w.close();
  }
  Reader r(path);
  std::size_t k = 0;
  while (const Row* row = r.next()) {
    for (std::size_t c = 1; c < 7; ++c)
      EXPECT_EQ(row->value(c), values[k++]);
  }
  EXPECT_EQ(k, values.size());
}

// The text is fmt's "{}" (what the writer used before std::to_chars), so logs read the same as
// before: fixed from 1e-4 to below 1e16, exponent form outside, across every binary exponent.
TEST(LogWriter, DoublesAreWrittenAsFmtWritesThem) {
  TempDir dir;
  Header h;
  h.columns = {"v"};
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                -1.0,
                                0.5,
                                1e-4,
                                1e16,
                                1e-5,
                                9.999e15,
                                1e17,
                                0.1,
                                1e308,
                                5e-324,
                                2.2250738585072014e-308,
                                1e22,
                                1e23,
                                123456.0,
                                1e5,
                                -7e-7,
                                0.99984411,
                                std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity(),
                                std::nextafter(1e-4, 0.0),
                                std::nextafter(1e16, 0.0)};
  std::mt19937_64 rng(3);
  for (int i = 0; i < 20000; ++i) {
    const double v = std::bit_cast<double>(rng());
    if (std::isfinite(v)) values.push_back(v);
  }
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < 20000; ++i)
    values.push_back(unit(rng));
  const std::string path = dir.file("f.csv");
  {
    Writer w(path, h);
    for (const double v : values) {
      w.cell(v);
      w.end_row();
    }
    w.close();
  }
  std::istringstream text(read_file(path));
  std::string line;
  ASSERT_TRUE(std::getline(text, line));
  ASSERT_EQ(line, "v");
  for (const double v : values) {
    ASSERT_TRUE(std::getline(text, line));
    ASSERT_EQ(line, fmt::format("{}", v));
  }
  EXPECT_FALSE(std::getline(text, line));
}

// cells() writes each value as fmt's "{}" does, comma separated: rows of every width, wider
// than it formats at once, and enough of them to cross the buffer's flushes.
TEST(LogWriter, CellsWritesEveryValueOfARow) {
  TempDir dir;
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  constexpr std::size_t kColumns = 151;
  Header h;
  for (std::size_t c = 0; c < kColumns; ++c)
    h.columns.push_back("c" + std::to_string(c));
  std::string expected = fmt::format("{}\n", fmt::join(h.columns, ","));
  const std::string path = dir.file("cells.csv");
  Writer w(path, h);
  for (int i = 0; i < 3000; ++i) {
    std::vector<double> row(static_cast<std::size_t>(1 + i % 150));
    for (double& v : row)
      v = i % 7 == 0 ? std::bit_cast<double>(rng()) : unit(rng);
    w.cell("x");
    w.cells(row);
    expected += fmt::format("x,{}", fmt::join(row, ","));
    for (std::size_t c = row.size() + 1; c < kColumns; ++c) {
      w.empty_cell();
      expected += ',';
    }
    w.end_row();
    expected += '\n';
  }
  w.close();
  EXPECT_GT(expected.size(), std::size_t{2} << 20);  // several flushes of the 256 KiB buffer
  EXPECT_EQ(read_file(path), expected);
}

TEST(LogWriter, TextCellsLongerThanTheBufferStayInOrder) {
  TempDir dir;
  Header h;
  h.columns = {"t", "note"};
  const std::string long_text(1 << 20, 'x');
  const std::string path = dir.file("long.csv");
  {
    Writer w(path, h);
    w.cell(1.0);
    w.cell(long_text);
    w.end_row();
    w.cell(2.0);
    w.cell("short");
    w.end_row();
    w.close();
  }
  EXPECT_EQ(read_file(path), "t,note\n1," + long_text + "\n2,short\n");
}

TEST(LogWriter, CellAfterCloseIsALogicError) {
  TempDir dir;
  Header h;
  h.columns = {"t"};
  Writer w(dir.file("c.csv"), h);
  w.cell(1.0);
  w.end_row();
  w.close();
  EXPECT_THROW(w.cell(2.0), std::logic_error);
}

TEST(LogWriter, CopyKeepsExtraColumnsVerbatim) {
  TempDir dir;
  const std::string in = dir.write(
      "in.csv", "# rate_hz=50\nt,gx,gy,gz,ax,ay,az,label\n0,1,2,3,4,5,6,walk\n1,1,2,3,4,5,6,\n");
  const std::string out = dir.file("out.csv");
  {
    Reader r(in);
    Writer w(out, r.header());
    while (const Row* row = r.next()) {
      for (std::size_t c = 0; c < row->size(); ++c)
        w.cell(row->text(c));
      w.end_row();
    }
    w.close();
  }
  EXPECT_EQ(read_file(out), read_file(in));
}

TEST(LogWriter, WrongCellCountIsALogicError) {
  TempDir dir;
  Header h;
  h.columns = {"a", "b"};
  Writer w(dir.file("x.csv"), h);
  w.cell(1.0);
  EXPECT_THROW(w.end_row(), std::logic_error);
}

TEST(LogWriter, FullDiskIsReported) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this system";
  Header h;
  h.columns = {"t"};
  Writer w("/dev/full", h);
  bool thrown = false;
  try {
    for (int i = 0; i < 100000; ++i) {
      w.cell(1.0);
      w.end_row();
    }
    w.close();
  } catch (const std::system_error& e) {
    thrown = true;
    EXPECT_EQ(e.code().value(), ENOSPC);
  }
  EXPECT_TRUE(thrown);
}

TEST(LogWriter, UncreatableFileIsASystemError) {
  Header h;
  h.columns = {"t"};
  EXPECT_THROW(Writer("/nonexistent/dir/x.csv", h), std::system_error);
}

}  // namespace
}  // namespace quatd::recording
