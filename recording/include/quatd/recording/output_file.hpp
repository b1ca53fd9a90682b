// SPDX-License-Identifier: MIT
// OutputFile: a file that appears complete or not at all (temporary file beside it + rename).
#pragma once

#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "quatd/recording/unique_fd.hpp"

namespace quatd::recording {

/// The output names the same file as an input (the same inode, through a symlink or a hard
/// link too): writing it would destroy the input.
class SameFileError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Writes `path` through a new temporary file in the same directory (`.NAME.XXXXXX`, created
/// O_EXCL with a unique name, so it never follows a symlink nor meets another writer's file).
/// commit() syncs it to disk, renames it over `path` and syncs the directory; an OutputFile
/// destroyed without commit() removes the temporary file. So an error never leaves a partial
/// output behind, and the file that was at `path` stays whole until the new one replaces it.
/// A symlink at `path` is replaced, never written through.
///
/// "-" is standard output, and an existing `path` that is not a regular file (/dev/null, a
/// FIFO, a terminal, /dev/stdout) is written directly: there is nothing to replace.
class OutputFile {
 public:
  /// Throws SameFileError when `path` is the same file as one of `inputs` ("-" is standard
  /// input), std::system_error naming the path when the file cannot be created.
  explicit OutputFile(const std::string& path, std::span<const std::string> inputs = {});
  ~OutputFile();
  OutputFile(OutputFile&& other) noexcept;
  OutputFile& operator=(OutputFile&&) = delete;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  [[nodiscard]] int fd() const noexcept { return fd_.get(); }
  /// The path as given ("<stdout>" for "-").
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// Writes everything; throws std::system_error naming the path (a full disk, a closed pipe).
  void write(std::string_view data);
  /// Makes the file complete at its path; throws std::system_error naming the path when that
  /// fails (the temporary file is then removed). Only the first call does anything.
  void commit();

 private:
  void discard() noexcept;

  std::string path_;
  std::string temp_;  // empty when writing directly
  UniqueFd fd_;
};

/// Writes `text` to `path` whole through an OutputFile (complete or not at all), refusing an
/// output that is one of `inputs`.
void write_output_file(const std::string& path, std::string_view text,
                       std::span<const std::string> inputs = {});

}  // namespace quatd::recording
