// SPDX-License-Identifier: MIT
#include "quatd/recording/writer.hpp"

#include <gtest/gtest.h>

#include <random>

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
