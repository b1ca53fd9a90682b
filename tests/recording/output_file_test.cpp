// SPDX-License-Identifier: MIT
#include "quatd/recording/output_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "quatd/recording/writer.hpp"
#include "temp_file.hpp"

namespace quatd::recording {
namespace {

using quatd::testing::read_file;
using quatd::testing::TempDir;
using ::testing::HasSubstr;

std::vector<std::string> names_in(const TempDir& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    names.push_back(e.path().filename().string());
  return names;
}

TEST(OutputFile, TheFileAppearsWholeOnlyAtCommit) {
  TempDir dir;
  const std::string path = dir.write("out.txt", "old");
  OutputFile out(path);
  out.write("new ");
  out.write("content");
  EXPECT_EQ(read_file(path), "old");  // not yet: the new bytes are in a file beside it
  EXPECT_EQ(names_in(dir).size(), 2u);
  out.commit();
  EXPECT_EQ(read_file(path), "new content");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"out.txt"});
}

TEST(OutputFile, WithoutCommitNothingIsLeftAndTheOldFileIsWhole) {
  TempDir dir;
  const std::string path = dir.write("out.txt", "old");
  {
    OutputFile out(path);
    out.write("partial");
  }
  EXPECT_EQ(read_file(path), "old");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"out.txt"});
  {
    OutputFile fresh(dir.file("new.txt"));
    fresh.write("x");
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("new.txt")));
}

TEST(OutputFile, ASymlinkIsReplacedNeverWrittenThrough) {
  TempDir dir;
  const std::string victim = dir.write("victim", "keep me");
  const std::string link = dir.file("out.txt");
  std::filesystem::create_symlink(victim, link);
  OutputFile out(link);
  out.write("output");
  out.commit();
  EXPECT_EQ(read_file(victim), "keep me");
  EXPECT_FALSE(std::filesystem::is_symlink(link));
  EXPECT_EQ(read_file(link), "output");
}

TEST(OutputFile, TheSameFileAsAnInputIsRefusedThroughLinksToo) {
  TempDir dir;
  const std::string in = dir.write("in.csv", "data");
  const std::string sym = dir.file("sym.csv");
  const std::string hard = dir.file("hard.csv");
  std::filesystem::create_symlink(in, sym);
  std::filesystem::create_hard_link(in, hard);
  for (const std::string& out : {in, sym, hard, dir.path().string() + "/./in.csv"}) {
    try {
      OutputFile f(out, std::vector<std::string>{in});
      ADD_FAILURE() << out << " accepted";
    } catch (const SameFileError& e) {
      EXPECT_THAT(e.what(), HasSubstr("would destroy the input")) << e.what();
    }
    EXPECT_EQ(read_file(in), "data");
  }
  // An output that merely has the input's name elsewhere is fine.
  OutputFile other(dir.file("other.csv"), std::vector<std::string>{in});
  other.commit();
}

TEST(OutputFile, ADeviceIsWrittenDirectly) {
  OutputFile null("/dev/null");
  null.write("discarded");
  null.commit();
  OutputFile full("/dev/full");
  try {
    full.write("x");
    full.commit();
    ADD_FAILURE() << "no error writing /dev/full";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code().value(), ENOSPC);
    EXPECT_THAT(e.what(), HasSubstr("/dev/full"));
  }
}

TEST(OutputFile, AMissingDirectoryIsASystemErrorNamingThePath) {
  try {
    OutputFile f("/nonexistent/dir/x.csv");
    ADD_FAILURE();
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/dir/x.csv"));
  }
}

TEST(LogWriter, AWriterDestroyedWithoutCloseLeavesNoPartialLog) {
  TempDir dir;
  const std::string path = dir.write("out.csv", "t\n1\n");
  {
    Header h;
    h.columns = {"t"};
    Writer w(path, h);
    for (int i = 0; i < 100000; ++i) {  // beyond the writer's buffer: bytes reach the disk
      w.cell(i * 1.0);
      w.end_row();
    }
  }
  EXPECT_EQ(read_file(path), "t\n1\n");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"out.csv"});
}

}  // namespace
}  // namespace quatd::recording
