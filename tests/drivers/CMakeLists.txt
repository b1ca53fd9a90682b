# SPDX-License-Identifier: MIT
quatd_test(drivers_protocols_test
  SOURCES imu_csv_test.cpp imuf_test.cpp witmotion_test.cpp
  LIBS quatd::drivers)
