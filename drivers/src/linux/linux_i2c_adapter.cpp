// SPDX-License-Identifier: MIT
// i2c-dev through I2C_RDWR (docs/driver-sources.md §3.1): one ioctl per register read (write the
// register number, repeated start, read), chunked at the adapter's limit. Transfer errors are
// returned as errno codes (ENXIO = address NAK, EIO = data NAK / bus error, ETIMEDOUT, EAGAIN =
// arbitration lost); only opening the bus throws.
#include "quatd/drivers/linux/linux_i2c_adapter.hpp"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <system_error>
#include <vector>

#include <fmt/format.h>

namespace quatd::drivers::linux_io {

struct LinuxI2cAdapter::Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

namespace {

class LinuxI2cDevice final : public RegisterBus {
 public:
  LinuxI2cDevice(std::shared_ptr<void> owner, int fd, std::string path, std::uint8_t address,
                 std::size_t max_read)
      : owner_(std::move(owner)),
        fd_(fd),
        path_(std::move(path)),
        address_(address),
        max_read_(max_read) {}

  Result<void> read(std::uint8_t reg, std::span<std::uint8_t> out) override {
    std::size_t done = 0;
    while (done < out.size()) {
      const std::size_t n = std::min(out.size() - done, max_read_);
      std::uint8_t r = static_cast<std::uint8_t>(reg + done);
      i2c_msg msgs[2]{};
      msgs[0].addr = address_;
      msgs[0].flags = 0;
      msgs[0].len = 1;
      msgs[0].buf = &r;
      msgs[1].addr = address_;
      msgs[1].flags = I2C_M_RD;
      msgs[1].len = static_cast<std::uint16_t>(n);
      msgs[1].buf = out.data() + done;
      i2c_rdwr_ioctl_data data{msgs, 2};
      if (::ioctl(fd_, I2C_RDWR, &data) < 0) return errno_error();
      done += n;
    }
    return {};
  }

  Result<void> write(std::uint8_t reg, std::span<const std::uint8_t> data) override {
    if (data.size() + 1 > LinuxI2cAdapter::kMaxMessageBytes)
      return error(std::errc::invalid_argument);
    buf_.assign(1, reg);
    buf_.insert(buf_.end(), data.begin(), data.end());
    i2c_msg msg{};
    msg.addr = address_;
    msg.flags = 0;
    msg.len = static_cast<std::uint16_t>(buf_.size());
    msg.buf = buf_.data();
    i2c_rdwr_ioctl_data d{&msg, 1};
    if (::ioctl(fd_, I2C_RDWR, &d) < 0) return errno_error();
    return {};
  }

  [[nodiscard]] std::string describe() const override {
    return fmt::format("{}@0x{:02X}", path_, address_);
  }

 private:
  std::shared_ptr<void> owner_;  // keeps the bus descriptor open
  int fd_;
  std::string path_;
  std::uint8_t address_;
  std::size_t max_read_;
  std::vector<std::uint8_t> buf_;
};

}  // namespace

LinuxI2cAdapter::LinuxI2cAdapter(std::string path, std::size_t max_read_bytes)
    : path_(std::move(path)),
      max_read_bytes_(std::clamp<std::size_t>(max_read_bytes, 1, kMaxMessageBytes)),
      fd_(std::make_shared<Fd>()) {
  fd_->fd = ::open(path_.c_str(), O_RDWR | O_CLOEXEC);
  if (fd_->fd < 0) {
    const int e = errno;
    throw std::system_error(e, std::generic_category(),
                            fmt::format("cannot open I2C bus {}", path_));
  }
  if (::ioctl(fd_->fd, I2C_FUNCS, &funcs_) < 0) {
    const int e = errno;
    throw std::system_error(
        e, std::generic_category(),
        fmt::format("{} is not an I2C adapter (I2C_FUNCS failed; is it an i2c-dev node?)", path_));
  }
  if (!(funcs_ & I2C_FUNC_I2C)) {
    throw std::system_error(
        EOPNOTSUPP, std::generic_category(),
        fmt::format("{}: adapter does not support plain I2C transfers (I2C_RDWR); functionality "
                    "mask 0x{:08X}",
                    path_, funcs_));
  }
}

LinuxI2cAdapter::~LinuxI2cAdapter() = default;

Result<std::unique_ptr<RegisterBus>> LinuxI2cAdapter::device(std::uint8_t address) {
  if (address < 0x03 || address > 0x77) return error(std::errc::invalid_argument);
  return std::unique_ptr<RegisterBus>(
      std::make_unique<LinuxI2cDevice>(fd_, fd_->fd, path_, address, max_read_bytes_));
}

}  // namespace quatd::drivers::linux_io
