// SPDX-License-Identifier: MIT
// quatctl fuse through the real binary: output shape, exit codes and error messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "quatd/recording/reader.hpp"
#include "temp_file.hpp"

namespace quatd::testing {
namespace {

using ::testing::HasSubstr;

TEST(QuatctlFuse, WritesOneUnitQuaternionRowPerInputRow) {
  TempDir dir;
  const std::string out = dir.file("out.csv");
  const auto r = quatctl({"fuse", kExcerpt, "-o", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("fused 8571 samples"));
  EXPECT_THAT(r.err, HasSubstr("error vs truth"));

  recording::ReaderOptions opt;
  opt.require_imu_columns = false;
  recording::Reader in(kExcerpt), res(out, opt);
  EXPECT_EQ(res.header().columns, (std::vector<std::string>{"t", "qw", "qx", "qy", "qz"}));
  std::size_t n = 0;
  while (const auto* row = in.next()) {
    const double t_in = row->value(0);
    const auto* o = res.next();
    ASSERT_NE(o, nullptr) << "output ends early at input line " << row->line();
    EXPECT_EQ(o->value(0), t_in);
    const double nq = std::sqrt(o->value(1) * o->value(1) + o->value(2) * o->value(2) +
                                o->value(3) * o->value(3) + o->value(4) * o->value(4));
    EXPECT_NEAR(nq, 1.0, 1e-12);
    ++n;
  }
  EXPECT_EQ(res.next(), nullptr);
  EXPECT_EQ(n, 8571u);
}

/// The rows of a fuse output, without its comment lines (they name the options given).
std::string fuse_rows(const std::string& path) {
  std::ifstream in(path);
  std::string line, rows;
  while (std::getline(in, line))
    if (line.empty() || line[0] != '#') rows += line + "\n";
  return rows;
}

TEST(QuatctlFuse, FilterSetsAnyParameterAsTheDaemonsKeyAndNamesBadOnes) {
  TempDir dir;
  const auto flag = quatctl({"fuse", kExcerpt, "-o", dir.file("a.csv"), "--no-mag"});
  ASSERT_EQ(flag.exit_code, 0) << flag.err;
  const auto key =
      quatctl({"fuse", kExcerpt, "-o", dir.file("b.csv"), "--filter", "use_mag=false"});
  ASSERT_EQ(key.exit_code, 0) << key.err;
  EXPECT_EQ(fuse_rows(dir.file("a.csv")), fuse_rows(dir.file("b.csv")));
  const auto slower =
      quatctl({"fuse", kExcerpt, "-o", dir.file("c.csv"), "--filter", "tau_acc_s=20"});
  ASSERT_EQ(slower.exit_code, 0) << slower.err;
  EXPECT_NE(fuse_rows(dir.file("c.csv")), fuse_rows(dir.file("a.csv")));
  const auto range =
      quatctl({"fuse", kExcerpt, "-o", dir.file("d.csv"), "--filter", "tau_acc_s=0"});
  EXPECT_EQ(range.exit_code, 2);
  EXPECT_THAT(range.err, HasSubstr("--filter tau_acc_s: 0 is out of range"));
  const auto unknown = quatctl({"fuse", kExcerpt, "-o", dir.file("d.csv"), "--filter", "tau=1"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("--filter tau: no such filter parameter"));
}

TEST(QuatctlFuse, UncertaintyAddsTheTwoBoundColumns) {
  TempDir dir;
  const std::string out = dir.file("out.csv");
  const auto r = quatctl({"fuse", kExcerpt, "-o", out, "--no-mag", "--uncertainty", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  recording::ReaderOptions opt;
  opt.require_imu_columns = false;
  recording::Reader res(out, opt);
  EXPECT_EQ(res.header().columns,
            (std::vector<std::string>{"t", "qw", "qx", "qy", "qz", "incl95_deg", "head95_deg"}));
  // In 6D the heading bound grows with the time integrated (a rest or a turn adds to it, it
  // never comes down by more than the time-stamp part, σ_t ω); the inclination bound stays a
  // few degrees.
  double first_head = -1.0, max_head = 0.0, last_head = 0.0;
  std::size_t n = 0;
  while (const auto* o = res.next()) {
    const double incl = std::stod(std::string(o->text(5)));
    last_head = std::stod(std::string(o->text(6)));
    // (The first samples, before the sample period is known, say 14°.)
    EXPECT_TRUE(incl >= 0.0 && (n < 10 || incl < 10.0)) << "line " << o->line();
    if (n == 300) first_head = last_head;  // ~1 s in
    max_head = std::max(max_head, last_head);
    EXPECT_GT(last_head, max_head - 1.0) << "line " << o->line();
    ++n;
  }
  EXPECT_EQ(n, 8571u);
  EXPECT_GT(last_head, first_head);
}

TEST(QuatctlFuse, NoMagIsReportedAs6D) {
  TempDir dir;
  const auto r = quatctl({"fuse", kExcerpt, "-o", dir.file("o.csv"), "--no-mag"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("mode: 6D (--no-mag)"));
}

TEST(QuatctlFuse, ALogWithAMagnetometerIsReportedAs9DEvenWhenItsEndIsDisturbed) {
  TempDir dir;
  // The excerpt with its magnetometer tripled over the last 5 s: the filter stops using it.
  std::ifstream in(kExcerpt);
  std::string text, line;
  int data_rows = 0;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#' && line[0] != 't' && ++data_rows > 8571 - 1430) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');)
        cells.push_back(c);
      cells.resize(std::max<std::size_t>(cells.size(), 10));
      for (int k = 7; k <= 9; ++k)
        cells[k] = std::to_string(3.0 * std::stod(cells[k]));
      line.clear();
      for (std::size_t k = 0; k < cells.size(); ++k)
        line += (k ? "," : "") + cells[k];
    }
    text += line + "\n";
  }
  const std::string log = dir.write("disturbed.csv", text);
  const auto r = quatctl({"fuse", log, "-o", dir.file("o.csv")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("mode: 9D (magnetometer in 8571 of 8571 samples; at the end field "
                               "disturbed"));
  const auto clean = quatctl({"fuse", kExcerpt, "-o", dir.file("c.csv")});
  EXPECT_THAT(clean.err, HasSubstr("at the end heading tied to magnetic north"));
}

TEST(QuatctlFuse, UsesTheSpeedColumnUnlessNoAid) {
  TempDir dir;
  const std::string car = dir.file("car.csv");
  ASSERT_EQ(
      quatctl({"simulate", "--motion", "vehicle", "--duration", "60", "--no-mag", "-q", "-o", car})
          .exit_code,
      0);
  const auto aided = quatctl({"fuse", car, "-o", dir.file("a.csv"), "--no-mag"});
  ASSERT_EQ(aided.exit_code, 0) << aided.err;
  EXPECT_THAT(aided.err, HasSubstr("speed aiding"));
  const auto plain = quatctl({"fuse", car, "-o", dir.file("p.csv"), "--no-mag", "--no-aid"});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_THAT(plain.err, ::testing::Not(HasSubstr("speed aiding")));
  EXPECT_THAT(plain.err, HasSubstr("(max "));
}

TEST(QuatctlFuse, MalformedLogExitsTwoNamingTheLine) {
  TempDir dir;
  const std::string bad =
      dir.write("bad.csv", "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,x,0,0,0,9.8\n");
  const auto r = quatctl({"fuse", bad, "-o", dir.file("o.csv")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.csv:3: column 3"));
}

// `fuse IN -o IN` used to truncate the log it was reading and leave partial output in it.
TEST(QuatctlFuse, AnOutputThatIsTheInputIsRefusedAndTheLogKept) {
  TempDir dir;
  const std::string log = dir.write("log.csv", read_file(kExcerpt));
  const std::string link = dir.file("link.csv");
  std::filesystem::create_symlink(log, link);
  for (const auto& out : {log, link}) {
    const auto r = quatctl({"fuse", log, "-o", out});
    EXPECT_EQ(r.exit_code, 2) << out;
    EXPECT_THAT(r.err, HasSubstr("would destroy the input")) << r.err;
    EXPECT_EQ(read_file(log), read_file(kExcerpt));
  }
  const auto through_link = quatctl({"fuse", link, "-o", log});
  EXPECT_EQ(through_link.exit_code, 2);
  EXPECT_EQ(read_file(log), read_file(kExcerpt));
}

// A malformed row half-way used to leave the rows before it as the output.
TEST(QuatctlFuse, AnErrorLeavesNoPartialOutputAndTheOldOneWhole) {
  TempDir dir;
  std::string text = read_file(kExcerpt);
  text += "99,0,x,0,0,0,9.8\n";
  const std::string bad = dir.write("bad.csv", text);
  const std::string out = dir.write("out.csv", "previous result\n");
  const auto r = quatctl({"fuse", bad, "-o", out});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(read_file(out), "previous result\n");
  const auto fresh = quatctl({"fuse", bad, "-o", dir.file("new.csv")});
  EXPECT_EQ(fresh.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir.file("new.csv")));
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path()))
    ++files;
  EXPECT_EQ(files, 2u);  // bad.csv, out.csv: no temporary file left
}

// The output as the writer of fmt's "{}" wrote it (tests/data/README.md): every value must read
// back to the same double, whatever formats it now. Values, not text, are compared.
TEST(QuatctlFuse, OutputValuesMatchTheRecordedOutputOfTheExcerpt) {
  TempDir dir;
  std::ifstream in(kExcerpt);
  std::string text, line;
  int data_rows = 0;
  while (std::getline(in, line)) {
    const bool data = !line.empty() && line[0] != '#' && line[0] != 't';
    if (data) ++data_rows;
    if (!data || (data_rows > 1500 && data_rows <= 3500)) text += line + "\n";
  }
  const std::string log = dir.write("rows.csv", text);
  const std::string out = dir.file("out.csv");
  const auto r = quatctl({"fuse", log, "-o", out, "--uncertainty", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;

  recording::ReaderOptions opt;
  opt.require_imu_columns = false;
  recording::Reader expected(QUATD_TEST_DATA "/fuse_broad21_rows1501-3500_uncertainty.csv", opt);
  recording::Reader got(out, opt);
  ASSERT_EQ(got.header().columns, expected.header().columns);
  // std::from_chars: the columns past qz are no known numeric column of the reader.
  const auto number = [](std::string_view cell) {
    double v = 0.0;
    const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
    EXPECT_TRUE(ec == std::errc() && end == cell.data() + cell.size()) << "'" << cell << "'";
    return v;
  };
  std::size_t rows = 0;
  while (const auto* e = expected.next()) {
    const auto* g = got.next();
    ASSERT_NE(g, nullptr) << "output ends early, expected line " << e->line();
    ASSERT_EQ(g->text(0), e->text(0)) << "line " << g->line();
    for (std::size_t c = 1; c < e->size(); ++c) {
      ASSERT_EQ(number(g->text(c)), number(e->text(c)))
          << "line " << g->line() << ", column " << c + 1 << ": '" << g->text(c) << "', recorded '"
          << e->text(c) << "'";
    }
    ++rows;
  }
  EXPECT_EQ(got.next(), nullptr);
  EXPECT_EQ(rows, 2000u);
}

// Without --uncertainty the filter does not track it (it never feeds back into the estimate):
// the orientation written must be the same text as with it, 6D and 9D.
TEST(QuatctlFuse, TheOrientationIsTheSameWithAndWithoutUncertainty) {
  TempDir dir;
  for (const bool no_mag : {false, true}) {
    std::vector<std::string> plain_args{"fuse", kExcerpt, "-o", dir.file("plain.csv"), "-q"};
    std::vector<std::string> with_args{"fuse",          kExcerpt, "-o", dir.file("with.csv"),
                                       "--uncertainty", "-q"};
    if (no_mag) {
      plain_args.emplace_back("--no-mag");
      with_args.emplace_back("--no-mag");
    }
    ASSERT_EQ(quatctl(plain_args).exit_code, 0);
    ASSERT_EQ(quatctl(with_args).exit_code, 0);
    recording::ReaderOptions opt;
    opt.require_imu_columns = false;
    recording::Reader plain(dir.file("plain.csv"), opt), with(dir.file("with.csv"), opt);
    std::size_t rows = 0;
    while (const auto* p = plain.next()) {
      const auto* w = with.next();
      ASSERT_NE(w, nullptr);
      for (std::size_t c = 0; c < 5; ++c)
        ASSERT_EQ(p->text(c), w->text(c)) << "line " << p->line() << ", column " << c + 1;
      ++rows;
    }
    EXPECT_EQ(with.next(), nullptr);
    EXPECT_EQ(rows, 8571u);
  }
}

TEST(QuatctlFuse, MissingInputExitsOne) {
  TempDir dir;
  const auto r = quatctl({"fuse", dir.file("nope.csv"), "-o", dir.file("o.csv")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("nope.csv"));
}

TEST(QuatctlFuse, MissingOutputOptionIsAUsageError) {
  const auto r = quatctl({"fuse", kExcerpt});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--output"));
}

TEST(Quatctl, UnknownSubcommandIsAUsageError) {
  const auto r = quatctl({"frobnicate"});
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace quatd::testing
