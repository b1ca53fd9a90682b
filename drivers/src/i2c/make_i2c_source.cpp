// SPDX-License-Identifier: MIT
// The composition of an I2C source from its URI with the Linux bus implementations.
#include <fmt/format.h>

#include "quatd/drivers/i2c/i2c_source.hpp"
#include "quatd/drivers/linux/gpiod_data_ready_line.hpp"
#include "quatd/drivers/linux/linux_i2c_adapter.hpp"

namespace quatd::drivers::i2c {

std::unique_ptr<Source> make_i2c_source(const SourceUri& uri, const Clock& clock,
                                        std::shared_ptr<spdlog::logger> logger) {
  if (uri.scheme != "i2c") {
    throw UriError(fmt::format("source URI '{}': not an i2c: URI", uri.original));
  }
  I2cOptions options = parse_i2c_options(uri);
  auto adapter = std::make_unique<linux_io::LinuxI2cAdapter>(options.bus_path);
  std::unique_ptr<DataReadyLine> drdy;
  if (options.drdy) {
    drdy = std::make_unique<linux_io::GpiodDataReadyLine>(options.drdy->chip, options.drdy->offset);
  }
  return std::make_unique<I2cSource>(std::move(options), std::move(adapter), std::move(drdy), clock,
                                     std::move(logger));
}

}  // namespace quatd::drivers::i2c
