# SPDX-License-Identifier: MIT
# quatd::recording: the CSV log format of docs/log-format.md (reader, writer, typed rows).
quatd_library(recording INSTALL
  SOURCES src/reader.cpp src/writer.cpp src/output_file.cpp src/imu_columns.cpp
  PUBLIC_DEPS quatd::fusion
  PRIVATE_DEPS fmt::fmt)
