// SPDX-License-Identifier: MIT
// PtyPair: an openpty() pair standing in for a serial device (the test writes the master).
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

namespace quatd::testing {

class PtyPair {
 public:
  PtyPair() {
    char name[256];
    termios raw{};
    cfmakeraw(&raw);
    if (openpty(&master_, &slave_, name, &raw, nullptr) != 0) std::abort();
    slave_path_ = name;
    fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  }
  ~PtyPair() {
    close_master();
    close_slave();
  }
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;

  [[nodiscard]] int master() const { return master_; }
  [[nodiscard]] int slave() const { return slave_; }
  [[nodiscard]] const std::string& slave_path() const { return slave_path_; }
  /// Gives the slave descriptor away (the caller closes it).
  int release_slave() {
    const int fd = slave_;
    slave_ = -1;
    return fd;
  }
  void close_slave() {
    if (slave_ >= 0) ::close(slave_);
    slave_ = -1;
  }
  void close_master() {
    if (master_ >= 0) ::close(master_);
    master_ = -1;
  }
  /// Writes everything, waiting at most 2 s in total for buffer space; false on failure.
  bool write_all(std::span<const std::uint8_t> data) const {
    std::size_t done = 0;
    int waits = 0;
    while (done < data.size()) {
      const ssize_t n = ::write(master_, data.data() + done, data.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
        continue;
      }
      if (++waits > 100) return false;
      pollfd p{master_, POLLOUT, 0};
      ::poll(&p, 1, 20);
    }
    return true;
  }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
};

}  // namespace quatd::testing
