// SPDX-License-Identifier: MIT
// A fuzz target without libFuzzer: runs every file named on the command line (a directory: every
// regular file in it, in name order) through LLVMFuzzerTestOneInput once. Built with any
// compiler, so the plain test suite replays the committed corpora and every crash input kept
// there (fuzz/CMakeLists.txt) without clang; the target's own invariant checks abort on a
// regression. Also what a developer without clang uses to reproduce a crash file.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

bool run_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "%s: cannot be read\n", path.c_str());
    return false;
  }
  const std::vector<char> bytes{std::istreambuf_iterator<char>(in),
                                std::istreambuf_iterator<char>()};
  if (in.bad()) {
    std::fprintf(stderr, "%s: read error\n", path.c_str());
    return false;
  }
  // Through a heap copy of exactly the input's size, as libFuzzer passes it, so that a read
  // past the end is the sanitizers' to find.
  std::vector<std::uint8_t> copy(bytes.begin(), bytes.end());
  LLVMFuzzerTestOneInput(copy.empty() ? nullptr : copy.data(), copy.size());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE|DIR...\n", argv[0]);
    return 2;
  }
  std::size_t inputs = 0;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path arg(argv[i]);
    std::error_code ec;
    if (std::filesystem::is_directory(arg, ec)) {
      std::vector<std::filesystem::path> files;
      for (const auto& entry : std::filesystem::directory_iterator(arg, ec))
        if (entry.is_regular_file()) files.push_back(entry.path());
      if (ec) {
        std::fprintf(stderr, "%s: %s\n", arg.c_str(), ec.message().c_str());
        return 1;
      }
      std::sort(files.begin(), files.end());
      for (const auto& f : files) {
        if (!run_file(f)) return 1;
        ++inputs;
      }
    } else {
      if (!run_file(arg)) return 1;
      ++inputs;
    }
  }
  if (inputs == 0) {
    // An empty corpus would make the replay test pass having checked nothing.
    std::fprintf(stderr, "no inputs found in the arguments\n");
    return 1;
  }
  std::printf("%zu inputs ran without a failure\n", inputs);
  return 0;
}
