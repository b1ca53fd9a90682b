# SPDX-License-Identifier: MIT
# Helpers shared by the test executables.
add_library(quatd_test_support STATIC run_process.cpp)
quatd_target_defaults(quatd_test_support)
target_include_directories(quatd_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                     ${CMAKE_CURRENT_SOURCE_DIR}/../recording)
