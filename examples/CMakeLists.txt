# SPDX-License-Identifier: MIT
# Examples built against an installed quatd: find_package(quatd) is all they need.
cmake_minimum_required(VERSION 3.25)
project(quatd_examples LANGUAGES CXX)
find_package(quatd 0.1 REQUIRED)
add_subdirectory(fuse_log)
add_subdirectory(watch)
