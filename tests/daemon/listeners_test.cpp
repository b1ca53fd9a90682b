// SPDX-License-Identifier: MIT
// The Unix listener's file gets its mode and group without ever following a symlink: a file
// swapped in between bind() and the permission calls must be left alone.
#include <grp.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "../recording/temp_file.hpp"
#include "quatd/daemon/listeners.hpp"

namespace quatd::daemon {
namespace {

mode_t mode_of(const std::string& path) {
  struct stat st {};
  EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
  return st.st_mode & 07777;
}

TEST(UnixListener, TheSocketFileHasTheModeAsItIsCreated) {
  testing::TempDir dir;
  for (const mode_t mode : {mode_t{0600}, mode_t{0660}, mode_t{0666}}) {
    const std::string path = (dir.path() / ("m" + std::to_string(mode) + ".sock")).string();
    mode_t seen = 0;
    const Fd fd = listen_unix(path, mode, "", [&] { seen = mode_of(path); });
    EXPECT_EQ(seen, mode) << "right after bind";
    EXPECT_EQ(mode_of(path), mode);
  }
}

TEST(UnixListener, ASymlinkSwappedInAfterBindIsNotFollowed) {
  testing::TempDir dir;
  const std::string path = (dir.path() / "q.sock").string();
  const std::string victim = (dir.path() / "victim").string();
  std::ofstream(victim) << "not yours\n";
  ::chmod(victim.c_str(), 0644);
  const struct group* g = ::getgrgid(::getegid());
  ASSERT_NE(g, nullptr);
  const auto swap = [&] {
    std::filesystem::rename(path, path + ".moved");
    std::filesystem::create_symlink(victim, path);
  };
  EXPECT_THROW((void)listen_unix(path, 0600, g->gr_name, swap), RuntimeError);
  EXPECT_EQ(mode_of(victim), 0644u);
  EXPECT_TRUE(std::filesystem::is_symlink(path));
}

}  // namespace
}  // namespace quatd::daemon
