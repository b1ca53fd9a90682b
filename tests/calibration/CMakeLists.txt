# SPDX-License-Identifier: MIT
quatd_test(calibration_test
  SOURCES ellipsoid_fit_test.cpp calibrate_test.cpp
  LIBS quatd::calibration quatd::sim)
