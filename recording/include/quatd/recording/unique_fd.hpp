// SPDX-License-Identifier: MIT
// UniqueFd: owns a file descriptor (or borrows one, for stdin/stdout) and closes it once.
#pragma once

#include <unistd.h>

#include <utility>

namespace quatd::recording {

class UniqueFd {
 public:
  UniqueFd() = default;
  UniqueFd(int fd, bool owned) noexcept : fd_(fd), owned_(owned) {}
  ~UniqueFd() { reset(); }
  UniqueFd(UniqueFd&& o) noexcept
      : fd_(std::exchange(o.fd_, -1)), owned_(std::exchange(o.owned_, false)) {}
  UniqueFd& operator=(UniqueFd&& o) noexcept {
    if (this != &o) {
      reset();
      fd_ = std::exchange(o.fd_, -1);
      owned_ = std::exchange(o.owned_, false);
    }
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;

  [[nodiscard]] int get() const noexcept { return fd_; }
  [[nodiscard]] bool owned() const noexcept { return owned_; }
  /// Closes an owned descriptor now; returns close()'s result (0 when nothing to close).
  int reset() noexcept {
    int rc = 0;
    if (owned_ && fd_ >= 0) rc = ::close(fd_);
    fd_ = -1;
    owned_ = false;
    return rc;
  }

 private:
  int fd_ = -1;
  bool owned_ = false;
};

}  // namespace quatd::recording
