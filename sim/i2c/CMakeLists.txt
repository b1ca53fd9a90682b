# SPDX-License-Identifier: MIT
# quatd::sim_i2c: the sim: scheme's emulated I2C chips — the generator feeding sim's register
# models, read by the real I2C driver, with scheduled faults. Apart from quatd::sim so that the
# generator and replay stay free of the chip models and the driver stack.
quatd_library(sim_i2c
  SOURCES src/chip_sim_source.cpp src/fault_schedule.cpp
  PUBLIC_DEPS quatd::sim quatd::sim_chips quatd::drivers
  PRIVATE_DEPS fmt::fmt spdlog::spdlog)
