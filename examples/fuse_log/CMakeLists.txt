# SPDX-License-Identifier: MIT
# Builds on its own (cmake -S examples/fuse_log, with CMAKE_PREFIX_PATH naming an installed quatd)
# or as part of examples/CMakeLists.txt, which has found quatd already.
cmake_minimum_required(VERSION 3.25)
project(quatd_fuse_log_example LANGUAGES CXX)
if(NOT TARGET quatd::recording)
  find_package(quatd 0.1 REQUIRED)
endif()
add_executable(fuse_log fuse_log.cpp)
target_compile_features(fuse_log PRIVATE cxx_std_20)
target_link_libraries(fuse_log PRIVATE quatd::recording quatd::fusion)
