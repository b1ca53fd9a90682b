// SPDX-License-Identifier: MIT
// libgpiod 1.6 C++ binding behind DataReadyLine. The event fd is polled with a zero timeout
// before every read, because event_read_multiple() blocks when nothing is pending.
#include "quatd/drivers/linux/gpiod_data_ready_line.hpp"

#include <poll.h>

#include <cerrno>
#include <system_error>

#include <fmt/format.h>

#include <gpiod.hpp>

namespace quatd::drivers::linux_io {

struct GpiodDataReadyLine::Impl {
  gpiod::chip chip;
  gpiod::line line;
  int fd = -1;
};

GpiodDataReadyLine::GpiodDataReadyLine(const std::string& chip, unsigned offset)
    : impl_(std::make_unique<Impl>()), description_(fmt::format("{}:{}", chip, offset)) {
  try {
    impl_->chip.open(chip);
  } catch (const std::system_error& e) {
    throw std::system_error(e.code(), fmt::format("cannot open GPIO chip '{}' for data-ready "
                                                  "line {}",
                                                  chip, description_));
  }
  try {
    impl_->line = impl_->chip.get_line(offset);
    impl_->line.request(gpiod::line_request{"quatd", gpiod::line_request::EVENT_RISING_EDGE, 0});
    impl_->fd = impl_->line.event_get_fd();
  } catch (const std::system_error& e) {
    throw std::system_error(e.code(),
                            fmt::format("cannot request data-ready line {}", description_));
  } catch (const std::exception& e) {
    // get_line throws std::out_of_range for an offset the chip does not have.
    throw std::system_error(
        std::make_error_code(std::errc::invalid_argument),
        fmt::format("cannot request data-ready line {}: {}", description_, e.what()));
  }
}

GpiodDataReadyLine::~GpiodDataReadyLine() = default;

int GpiodDataReadyLine::fd() const noexcept {
  return impl_->fd;
}

Result<std::size_t> GpiodDataReadyLine::read_edges(std::vector<std::int64_t>& out) {
  std::size_t n = 0;
  for (;;) {
    pollfd p{impl_->fd, POLLIN, 0};
    const int r = ::poll(&p, 1, 0);
    if (r < 0) {
      if (errno == EINTR) continue;
      return errno_error();
    }
    if (r == 0 || !(p.revents & POLLIN)) return n;
    try {
      for (const auto& ev : impl_->line.event_read_multiple()) {
        if (ev.event_type != gpiod::line_event::RISING_EDGE) continue;
        out.push_back(static_cast<std::int64_t>(ev.timestamp.count()));
        ++n;
      }
    } catch (const std::system_error& e) {
      return tl::unexpected(e.code());
    }
  }
}

}  // namespace quatd::drivers::linux_io
