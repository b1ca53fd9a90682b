# SPDX-License-Identifier: MIT
# quatd::sim: replay of recorded logs and synthetic motion with exact truth, both as Sources.
quatd_library(sim
  SOURCES src/paced_source.cpp src/replay_source.cpp src/motion.cpp src/field_model.cpp
          src/sensor_model.cpp src/generator.cpp src/sim_options.cpp src/sim_log.cpp
          src/sim_source.cpp src/sources.cpp
  PUBLIC_DEPS quatd::drivers quatd::recording quatd::fusion
  PRIVATE_DEPS fmt::fmt)
add_subdirectory(chips)
add_subdirectory(i2c)
