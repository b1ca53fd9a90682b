# SPDX-License-Identifier: MIT
# quatd::drivers: the Sample and Source interfaces, bus interfaces, protocols, chip drivers
# and their Linux bus implementations.
quatd_library(drivers
  SOURCES src/source_uri.cpp
  PUBLIC_DEPS quatd::fusion tl::expected
  PRIVATE_DEPS fmt::fmt)
