# SPDX-License-Identifier: MIT
# quatd::client: the client side of socket protocol v1 (connect, watch, typed records from
# JSON lines and binary frames), shared by quatctl, the tests, the benchmarks and installed for
# other programs (find_package(quatd) → quatd::client).
quatd_library(client INSTALL
  SOURCES src/connection.cpp src/binary_frame.cpp src/record.cpp src/shm_ring.cpp
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json)
