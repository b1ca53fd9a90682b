# SPDX-License-Identifier: MIT
# quatd::sim: replay of recorded logs and synthetic motion with exact truth, both as Sources.
quatd_library(sim
  SOURCES src/paced_source.cpp src/replay_source.cpp
  PUBLIC_DEPS quatd::drivers quatd::recording quatd::fusion
  PRIVATE_DEPS fmt::fmt)
