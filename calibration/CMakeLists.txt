# SPDX-License-Identifier: MIT
# quatd::calibration: fitting sensor calibrations from recorded samples (rests, ellipsoid fits,
# sphere coverage) and writing them as TOML. Eigen does the linear algebra.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
quatd_library(calibration
  SOURCES src/ellipsoid_fit.cpp src/sphere_coverage.cpp src/blocks.cpp src/calibrate.cpp
          src/calibration_toml.cpp
  PUBLIC_DEPS quatd::fusion
  PRIVATE_DEPS Eigen3::Eigen fmt::fmt)
