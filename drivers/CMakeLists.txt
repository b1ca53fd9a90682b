# SPDX-License-Identifier: MIT
# quatd::drivers: the Sample and Source interfaces, bus interfaces, protocols, chip drivers
# and their Linux bus implementations.
quatd_library(drivers
  SOURCES
    src/source_uri.cpp
    # serial protocols
    src/protocols/imu_csv.cpp
    src/protocols/imuf.cpp
    src/protocols/protocol_table.cpp
    src/protocols/witmotion.cpp
    # serial ports and the serial source
    src/serial/clock_mapper.cpp
    src/serial/libserialport_port.cpp
    src/serial/open_serial_port.cpp
    src/serial/serial_source.cpp
    src/serial/termios_port.cpp
  PUBLIC_DEPS quatd::fusion tl::expected spdlog::spdlog
  PRIVATE_DEPS fmt::fmt PkgConfig::LIBSERIALPORT)
