// SPDX-License-Identifier: MIT
#include "quatd/recording/reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/writer.hpp"
#include "temp_file.hpp"

namespace quatd::recording {
namespace {

using quatd::testing::TempDir;
using ::testing::HasSubstr;

constexpr const char* kSmall =
    "# source=unit test\n"
    "# rate_hz=100\n"
    "# a plain comment\n"
    "t,gx,gy,gz,ax,ay,az,mx,my,mz,note\n"
    "0.00,0.1,0.2,0.3,0,0,9.81,20,0,-40,first\n"
    "# a comment between rows\n"
    "0.01,0.1,0.2,0.3,0,0,9.81,,,,\n"
    "\n"
    "0.02,+1e-3,-2.5E2,0,0,0,9.81,21,1,-39,x y\n";

TEST(LogReader, ReadsHeaderMetadataCommentsAndRows) {
  TempDir dir;
  Reader r(dir.write("a.csv", kSmall));
  EXPECT_EQ(r.header().columns.size(), 11u);
  EXPECT_EQ(r.header().meta("rate_hz"), "100");
  EXPECT_EQ(r.header().meta("source"), "unit test");
  EXPECT_EQ(r.header().meta("missing"), std::nullopt);
  EXPECT_EQ(r.header().comments.size(), 3u);
  EXPECT_EQ(r.header().index("note"), 10u);

  const Row* row = r.next();
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->line(), 5u);
  EXPECT_DOUBLE_EQ(row->value(1), 0.1);
  EXPECT_EQ(row->text(10), "first");
  row = r.next();
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->line(), 7u);
  EXPECT_FALSE(row->has(7));
  EXPECT_TRUE(std::isnan(row->value(7)));
  EXPECT_FALSE(row->has(10));
  row = r.next();
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->line(), 9u);
  EXPECT_DOUBLE_EQ(row->value(1), 1e-3);
  EXPECT_DOUBLE_EQ(row->value(2), -250.0);
  EXPECT_EQ(row->text(10), "x y");
  EXPECT_EQ(r.next(), nullptr);
  EXPECT_EQ(r.next(), nullptr);
}

TEST(LogReader, AcceptsCrlfBomAndAFinalCommentWithoutNewline) {
  TempDir dir;
  Reader r(dir.write("a.csv",
                     "\xEF\xBB\xBFt,gx,gy,gz,ax,ay,az\r\n1,2,3,4,5,6,7\r\n2,2,3,4,5,6,8\r\n# end"));
  const Row* row = r.next();
  ASSERT_NE(row, nullptr);
  EXPECT_DOUBLE_EQ(row->value(6), 7.0);
  row = r.next();
  ASSERT_NE(row, nullptr);
  EXPECT_DOUBLE_EQ(row->value(6), 8.0);
  EXPECT_EQ(r.next(), nullptr);
}

// A writer cut off mid-row leaves a prefix that may read as a valid row ("9." of "9.81"); a
// row counts only with its newline.
TEST(LogReader, ALastRowWithoutNewlineIsALogCutShort) {
  TempDir dir;
  for (const std::string cut : {"2,2,3,4,5,6,9.", "2,2,3,4,5,6,9", "2,2,3,4,5,6,9.81"}) {
    Reader r(dir.write("cut.csv", "t,gx,gy,gz,ax,ay,az\n1,2,3,4,5,6,7\n" + cut));
    ASSERT_NE(r.next(), nullptr);
    try {
      r.next();
      ADD_FAILURE() << "accepted '" << cut << "'";
    } catch (const FormatError& e) {
      EXPECT_EQ(e.line(), 3u);
      EXPECT_THAT(e.what(), HasSubstr("cut.csv:3: the last line has no newline")) << e.what();
    }
  }
}

TEST(LogReader, ANonblockingReaderWaitsForAFifoAndGoesOnWhereItWas) {
  TempDir dir;
  const std::string fifo = dir.file("log.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ReaderOptions o;
  o.nonblocking = true;
  Reader r(fifo, o);  // a FIFO without a writer: neither the open nor the reads wait
  EXPECT_FALSE(r.has_header());
  EXPECT_THROW(r.next(), WouldBlock);
  const int w = ::open(fifo.c_str(), O_WRONLY | O_CLOEXEC);
  ASSERT_GE(w, 0);
  const auto put = [w](std::string_view text) {
    ASSERT_EQ(::write(w, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  };
  EXPECT_THROW(r.next(), WouldBlock);  // a writer, but no data yet
  put("# rate_hz=100\nt,gx,gy,");
  EXPECT_THROW(r.next(), WouldBlock);
  EXPECT_FALSE(r.has_header());
  put("gz,ax,ay,az\n1,2,3,4,5,6,7\n2,2,3");
  const Row* row = r.next();
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(r.header().meta("rate_hz"), "100");
  EXPECT_DOUBLE_EQ(row->value(6), 7.0);
  EXPECT_THROW(r.next(), WouldBlock);  // half a row
  put(",4,5,6,8\n");
  row = r.next();
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->line(), 4u);
  EXPECT_DOUBLE_EQ(row->value(6), 8.0);
  ::close(w);
  EXPECT_EQ(r.next(), nullptr);  // the writer has closed: the end
}

struct Malformed {
  const char* name;
  std::string content;
  std::size_t line;
  std::size_t column;
  const char* message;
  // ctest and gtest print the case by its name, not as a dump of its bytes.
  friend void PrintTo(const Malformed& c, std::ostream* os) { *os << c.name; }
};

class LogReaderMalformed : public ::testing::TestWithParam<Malformed> {};

TEST_P(LogReaderMalformed, ReportsFileLineAndColumn) {
  TempDir dir;
  const auto& m = GetParam();
  const std::string path = dir.write("bad.csv", m.content);
  try {
    Reader r(path);
    while (r.next()) {
    }
    FAIL() << "no error for " << m.name;
  } catch (const FormatError& e) {
    EXPECT_EQ(e.line(), m.line) << e.what();
    EXPECT_EQ(e.column(), m.column) << e.what();
    EXPECT_THAT(e.what(), HasSubstr(m.message));
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
}

const std::string kHead = "t,gx,gy,gz,ax,ay,az\n";

INSTANTIATE_TEST_SUITE_P(
    Table, LogReaderMalformed,
    ::testing::Values(
        Malformed{"empty file", "", 0, 0, "no header"},
        Malformed{"only comments", "# x=1\n# y\n", 2, 0, "no header"},
        Malformed{"missing required column", "t,gx,gy,gz,ax,ay\n", 1, 0, "'az'"},
        Malformed{"duplicate column", "t,gx,gx,gy,gz,ax,ay,az\n", 1, 3, "duplicate"},
        Malformed{"empty column name", "t,gx,,gy,gz,ax,ay,az\n", 1, 3, "empty column name"},
        Malformed{"not a number", kHead + "0,1,2,abc,4,5,6\n", 2, 4, "not a number: 'abc'"},
        Malformed{"trailing junk", kHead + "0,1,2,3x,4,5,6\n", 2, 4, "not a number"},
        Malformed{"too few cells", kHead + "0,1,2,3,4,5\n", 2, 0, "6 cells"},
        // A number read in place up to something other than its comma is the slow path's to
        // report, as before.
        Malformed{"junk after the last number", kHead + "0,1,2,3,4,5,6x\n", 2, 7, "not a number"},
        Malformed{"blank inside a number", kHead + "0,1,2,3 4,4,5,6\n", 2, 4, "not a number"},
        Malformed{"two points", kHead + "0,1.5.5,2,3,4,5,6\n", 2, 2, "not a number: '1.5.5'"},
        Malformed{"too few cells, crlf", kHead + "0,1,2,3,4,5\r\n", 2, 0, "6 cells"},
        Malformed{"too many cells", kHead + "0,1,2,3,4,5,6,7\n", 2, 0, "more cells"},
        Malformed{"time backwards", kHead + "1,1,2,3,4,5,6\n0.5,1,2,3,4,5,6\n", 3, 1, "backwards"},
        Malformed{"empty time", kHead + ",1,2,3,4,5,6\n", 2, 1, "empty sample time"},
        Malformed{"infinite time", kHead + "inf,1,2,3,4,5,6\n", 2, 1, "not finite"},
        Malformed{"binary garbage", kHead + std::string("\x01\x02\xff,1,2,3,4,5,6\n"), 2, 1,
                  "not a number"}),
    [](const ::testing::TestParamInfo<Malformed>& p) {
      std::string n = p.param.name;
      for (char& c : n)
        c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      return n;
    });

std::size_t open_descriptors() {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/fd"))
    ++n;
  return n;
}

TEST(LogReader, AConstructorThatThrowsClosesItsFile) {
  // Found by fuzzing: a header error used to leak the descriptor until open() hit EMFILE.
  TempDir dir;
  const std::string bad = dir.write("bad.csv", "t,gx\n");
  const std::size_t before = open_descriptors();
  for (int i = 0; i < 100; ++i)
    EXPECT_THROW(Reader{bad}, FormatError);
  EXPECT_EQ(open_descriptors(), before);
}

TEST(LogReader, MissingFileIsASystemError) {
  EXPECT_THROW(Reader("/nonexistent/dir/x.csv"), std::system_error);
}

TEST(LogReader, LinesLongerThanTheBlockAreRead) {
  TempDir dir;
  std::string note(3 << 20, 'n');  // 3 MiB cell: far larger than a block
  Reader r(dir.write("long.csv",
                     "t,gx,gy,gz,ax,ay,az,note\n0,1,2,3,4,5,6," + note + "\n1,1,2,3,4,5,6,x\n"));
  const Row* row = r.next();
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->text(7).size(), note.size());
  row = r.next();
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->text(7), "x");
}

TEST(LogReader, StreamsManyBlocksWithConstantRowStorage) {
  TempDir dir;
  std::string content = kHead;
  const int n = 200000;  // ≈ 7 MB: several read blocks, rows cut at block edges
  for (int i = 0; i < n; ++i)
    content += std::to_string(i * 0.001) + ",0.1,0.2,0.3,0,0,9.81\n";
  Reader r(dir.write("big.csv", content));
  int count = 0;
  double last = -1;
  while (const Row* row = r.next()) {
    EXPECT_GT(row->value(0), last);
    last = row->value(0);
    ++count;
  }
  EXPECT_EQ(count, n);
}

// Every form a numeric cell may take, read in place or not: the value std::from_chars gives
// its trimmed text (without a leading '+'), the text as in the file.
TEST(LogReader, ReadsEveryCellFormAsFromCharsReadsIt) {
  std::mt19937_64 rng(23);
  auto pick = [&](int n) { return static_cast<int>(rng() % static_cast<std::uint64_t>(n)); };
  auto digits = [&](int n) {
    std::string d;
    for (int k = 0; k < n; ++k)
      d += static_cast<char>('0' + pick(10));
    return d;
  };
  auto number = [&]() -> std::string {
    switch (pick(8)) {
      case 0:
        return digits(1 + pick(3));
      case 1:
        return digits(pick(3)) + "." + digits(1 + pick(12)) + (pick(2) ? "e" : "E") +
               (pick(2) ? "-" : "+") + std::to_string(pick(30));
      case 2:
        return digits(1 + pick(25)) + "." + digits(pick(25));  // past 19 digits too
      case 3:
        return pick(2) ? "nan" : "inf";
      case 4:
        return digits(1) + ".";
      default:
        return digits(1 + pick(3)) + "." + digits(1 + pick(18));
    }
  };
  const std::vector<std::string> blanks = {"", "", "", " ", "\t", "  "};
  constexpr int kRows = 20000;
  constexpr std::size_t kColumns = 8;  // t,gx,gy,gz,ax,ay,az,speed
  std::string content = "t,gx,gy,gz,ax,ay,az,speed\n";
  std::vector<std::vector<std::string>> cells(kRows);
  for (int i = 0; i < kRows; ++i) {
    for (std::size_t c = 0; c < kColumns; ++c) {
      std::string cell = c == 0 ? std::to_string(i) + "." + digits(pick(4)) : number();
      if (c > 0 && pick(10) == 0) cell = "";  // not measured
      if (!cell.empty() && cell[0] != 'n' && cell[0] != 'i' && pick(4) == 0) {
        cell.insert(0, pick(3) == 0 && c > 0 ? "-" : "+");
      }
      cells[i].push_back(cell);
      content += blanks[pick(6)] + cell + blanks[pick(6)];
      content += c + 1 < kColumns ? "," : (pick(4) == 0 ? "\r\n" : "\n");
    }
  }
  TempDir dir;
  Reader r(dir.write("forms.csv", content));
  for (int i = 0; i < kRows; ++i) {
    const Row* row = r.next();
    ASSERT_NE(row, nullptr);
    for (std::size_t c = 0; c < kColumns; ++c) {
      const std::string& cell = cells[i][c];
      ASSERT_EQ(row->text(c), cell) << "line " << row->line();
      ASSERT_EQ(row->has(c), !cell.empty()) << "line " << row->line();
      if (cell.empty()) {
        EXPECT_TRUE(std::isnan(row->value(c)));
        continue;
      }
      const char* first = cell.data() + (cell[0] == '+' ? 1 : 0);
      double expected = 0.0;
      const auto [end, ec] = std::from_chars(first, cell.data() + cell.size(), expected);
      ASSERT_TRUE(ec == std::errc() && end == cell.data() + cell.size()) << cell;
      ASSERT_EQ(std::bit_cast<std::uint64_t>(row->value(c)), std::bit_cast<std::uint64_t>(expected))
          << "line " << row->line() << ", column " << c + 1 << ": '" << cell << "'";
    }
  }
  EXPECT_EQ(r.next(), nullptr);
}

TEST(ImuColumns, TypedRecordWithOptionalGroups) {
  TempDir dir;
  Reader r(dir.write("a.csv",
                     "t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz,movement\n"
                     "0.5,1,2,3,4,5,6,7,8,9,1,0,0,0,1\n"
                     "0.6,1,2,3,4,5,6,,,,,,,,0\n"));
  const ImuColumns cols(r.header(), r.path());
  EXPECT_TRUE(cols.has_mag());
  EXPECT_TRUE(cols.has_truth());
  const ImuRecord a = cols.record(*r.next());
  EXPECT_DOUBLE_EQ(a.t_s, 0.5);
  EXPECT_EQ(a.gyro, (fusion::Vec3{1, 2, 3}));
  EXPECT_EQ(a.accel, (fusion::Vec3{4, 5, 6}));
  ASSERT_TRUE(a.mag);
  EXPECT_EQ(*a.mag, (fusion::Vec3{7, 8, 9}));
  ASSERT_TRUE(a.truth);
  EXPECT_EQ(a.movement, true);
  const ImuRecord b = cols.record(*r.next());
  EXPECT_FALSE(b.mag);
  EXPECT_FALSE(b.truth);
  EXPECT_EQ(b.movement, false);
}

TEST(ImuColumns, SpeedColumnIsOptionalPerRowAndRoundTrips) {
  TempDir dir;
  const std::string path = dir.file("speed.csv");
  Header h;
  h.columns = {"t", "gx", "gy", "gz", "ax", "ay", "az", "speed"};
  {
    Writer w(path, h);
    for (const double t : {0.0, 0.01}) {
      w.cell(t);
      for (int i = 0; i < 6; ++i)
        w.cell(0.1 * i);
      if (t == 0.0) {
        w.cell(13.370000000000001);
      } else {
        w.empty_cell();  // no speed measured for this sample
      }
      w.end_row();
    }
    w.close();
  }
  Reader r(path);
  const ImuColumns cols(r.header(), r.path());
  EXPECT_TRUE(cols.has_speed());
  EXPECT_EQ(cols.record(*r.next()).speed_m_s, 13.370000000000001);
  EXPECT_FALSE(cols.record(*r.next()).speed_m_s);
  Reader bad(dir.write("bad.csv", "t,gx,gy,gz,ax,ay,az,speed\n0,0,0,0,0,0,9.8,fast\n"));
  EXPECT_THROW((void)bad.next(), FormatError);  // a known column: numbers only
  Reader none(dir.write("none.csv", "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n"));
  EXPECT_FALSE(ImuColumns(none.header(), none.path()).has_speed());
}

TEST(ImuColumns, PartialGroupsAndEmptyGyroAreErrors) {
  TempDir dir;
  {
    Reader r(dir.write("a.csv", "t,gx,gy,gz,ax,ay,az,mx,my\n"));
    EXPECT_THROW(ImuColumns(r.header(), r.path()), FormatError);
  }
  {
    Reader r(dir.write("b.csv", "t,gx,gy,gz,ax,ay,az,mx,my,mz\n0,1,2,3,4,5,6,1,,3\n"));
    const ImuColumns cols(r.header(), r.path());
    try {
      (void)cols.record(*r.next());
      FAIL();
    } catch (const FormatError& e) {
      EXPECT_EQ(e.line(), 2u);
      EXPECT_EQ(e.column(), 9u);
    }
  }
  {
    Reader r(dir.write("c.csv", "t,gx,gy,gz,ax,ay,az\n0,1,,3,4,5,6\n"));
    const ImuColumns cols(r.header(), r.path());
    EXPECT_THROW((void)cols.record(*r.next()), FormatError);
  }
}

TEST(TimeConversion, SecondsToNanosecondsRounds) {
  EXPECT_EQ(seconds_to_ns(0.0035), 3'500'000);
  EXPECT_EQ(seconds_to_ns(1234.000000001), 1'234'000'000'001);
  EXPECT_EQ(seconds_to_ns(-0.5), -500'000'000);
  EXPECT_DOUBLE_EQ(ns_to_seconds(1'500'000'000), 1.5);
}

}  // namespace
}  // namespace quatd::recording
