# SPDX-License-Identifier: MIT
# Builds on its own (cmake -S examples/watch, with CMAKE_PREFIX_PATH naming an installed quatd)
# or as part of examples/CMakeLists.txt, which has found quatd already.
cmake_minimum_required(VERSION 3.25)
project(quatd_watch_example LANGUAGES CXX)
if(NOT TARGET quatd::client)
  find_package(quatd 0.1 REQUIRED)
endif()
add_executable(watch watch.cpp)
target_compile_features(watch PRIVATE cxx_std_20)
target_link_libraries(watch PRIVATE quatd::client)
