# SPDX-License-Identifier: MIT
# quatd::fusion: maths value types and the orientation filter. Depends on nothing.
quatd_library(fusion INSTALL SOURCES src/quaternion.cpp src/filter.cpp src/low_pass.cpp
                                     src/rest_detector.cpp src/mag_reference.cpp src/mag_calibrator.cpp src/error_metrics.cpp
                                     src/uncertainty.cpp src/param_table.cpp)
