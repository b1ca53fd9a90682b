// SPDX-License-Identifier: MIT
// The temporary file is created with O_CREAT | O_EXCL | O_NOFOLLOW under a random name (retried
// when taken) rather than by mkostemp(), so that its mode follows the umask as any new file's.
#include "quatd/recording/output_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <random>
#include <system_error>
#include <utility>

#include <fmt/format.h>

namespace quatd::recording {
namespace {

constexpr int kNameAttempts = 100;

[[noreturn]] void fail(int err, const std::string& what) {
  throw std::system_error(err, std::generic_category(), what);
}

bool same_file(const struct stat& a, const struct stat& b) {
  return a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

std::string directory_of(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string name_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// A directory's fsync makes the rename itself durable; file systems that cannot sync a
// directory say EINVAL, which is not a failure of this file.
int sync_directory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return errno;
  const int rc = ::fsync(fd) == 0 || errno == EINVAL ? 0 : errno;
  ::close(fd);
  return rc;
}

}  // namespace

OutputFile::OutputFile(const std::string& path, std::span<const std::string> inputs)
    : path_(path == "-" ? "<stdout>" : path) {
  struct stat out {};
  const bool exists =
      (path == "-" ? ::fstat(STDOUT_FILENO, &out) : ::stat(path.c_str(), &out)) == 0;
  for (const auto& in : inputs) {
    struct stat st {};
    const int rc = in == "-" ? ::fstat(STDIN_FILENO, &st) : ::stat(in.c_str(), &st);
    if (exists && rc == 0 && S_ISREG(st.st_mode) && same_file(st, out)) {
      throw SameFileError(
          fmt::format("output {} is the input {}: writing it would destroy the input", path_, in));
    }
  }
  if (path == "-") {
    fd_ = UniqueFd(STDOUT_FILENO, false);
    return;
  }
  if (exists && !S_ISREG(out.st_mode)) {
    // Nothing to replace: open it as it is, creating and truncating nothing, and check that
    // it is still no regular file (the path may have changed since the stat).
    fd_ = UniqueFd(::open(path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC), true);
    if (fd_.get() < 0) fail(errno, "cannot create " + path);
    struct stat now {};
    if (::fstat(fd_.get(), &now) == 0 && !S_ISREG(now.st_mode)) return;
    fd_.reset();
  }
  const std::string stem = fmt::format("{}/.{}.", directory_of(path), name_of(path));
  std::random_device random;
  for (int attempt = 0; attempt < kNameAttempts; ++attempt) {
    std::string temp = fmt::format("{}{:08x}", stem, random());
    const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd >= 0) {
      fd_ = UniqueFd(fd, true);
      temp_ = std::move(temp);
      return;
    }
    if (errno != EEXIST) fail(errno, "cannot create " + path);
  }
  fail(EEXIST, "cannot create " + path + " (no free temporary name beside it)");
}

OutputFile::~OutputFile() {
  discard();
}

OutputFile::OutputFile(OutputFile&& other) noexcept
    : path_(std::move(other.path_)),
      temp_(std::exchange(other.temp_, {})),
      fd_(std::move(other.fd_)) {}

void OutputFile::discard() noexcept {
  fd_.reset();
  if (!temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
}

void OutputFile::write(std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::write(fd_.get(), data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(errno, "cannot write " + path_);
    }
    data.remove_prefix(static_cast<std::size_t>(n));
  }
}

void OutputFile::commit() {
  if (temp_.empty()) {
    // Written directly. close() reports delayed write errors (NFS, some disks).
    if (fd_.owned() && fd_.reset() != 0) fail(errno, "cannot close " + path_);
    fd_.reset();
    return;
  }
  // The data must be on disk before the name points at it, or a crash could leave an empty
  // file where the old one was.
  if (::fsync(fd_.get()) != 0 || fd_.reset() != 0) {
    const int err = errno;
    discard();
    fail(err, "cannot write " + path_);
  }
  if (::rename(temp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    discard();
    fail(err, fmt::format("cannot rename {} to {}", temp_, path_));
  }
  temp_.clear();
  if (const int err = sync_directory(directory_of(path_)); err != 0) {
    fail(err, "cannot sync the directory of " + path_);
  }
}

void write_output_file(const std::string& path, std::string_view text,
                       std::span<const std::string> inputs) {
  OutputFile out(path, inputs);
  out.write(text);
  out.commit();
}

}  // namespace quatd::recording
