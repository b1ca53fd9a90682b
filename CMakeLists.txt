# SPDX-License-Identifier: MIT
# quatd: IMU samples in, orientation out.
cmake_minimum_required(VERSION 3.25)
project(quatd VERSION 0.1.0 LANGUAGES CXX C DESCRIPTION "IMU orientation daemon")

option(QUATD_BUILD_TESTS "Build the GoogleTest suite" ON)
option(QUATD_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(QUATD_WERROR "Treat warnings as errors" ON)
option(QUATD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(QUATD_TSAN "Build with ThreadSanitizer" OFF)
option(QUATD_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(cmake/QuatdTarget.cmake)

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(tl-expected REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(tomlplusplus REQUIRED)
pkg_check_modules(LIBSERIALPORT REQUIRED IMPORTED_TARGET libserialport)
pkg_check_modules(LIBGPIOD REQUIRED IMPORTED_TARGET libgpiodcxx)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_subdirectory(fusion)
add_subdirectory(recording)
add_subdirectory(drivers)
add_subdirectory(sim)
add_subdirectory(client)
add_subdirectory(daemon)
add_subdirectory(quatctl)

if(QUATD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(QUATD_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(QUATD_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

include(CMakePackageConfigHelpers)
set(QUATD_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/quatd)
install(EXPORT quatdTargets NAMESPACE quatd:: DESTINATION ${QUATD_CMAKE_DIR})
configure_package_config_file(cmake/quatdConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/quatdConfig.cmake INSTALL_DESTINATION ${QUATD_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/quatdConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/quatdConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/quatdConfigVersion.cmake DESTINATION ${QUATD_CMAKE_DIR})

install(FILES README.md LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md")
