# SPDX-License-Identifier: MIT
# quatd::client: the client side of socket protocol v1 (connect, send a command, read a line or
# a binary frame), shared by quatctl, the tests and the benchmarks.
quatd_library(client INSTALL
  SOURCES src/connection.cpp src/binary_frame.cpp
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json)
