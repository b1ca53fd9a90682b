# SPDX-License-Identifier: MIT
# quatctl: one file per subcommand.
add_executable(quatctl
  main.cpp
  allan.cpp
  allan_deviation.cpp
  calibrate.cpp
  calibrate_live.cpp
  eval.cpp
  fuse.cpp
  plot.cpp
  daemon_client.cpp
  query.cpp
  read_serial.cpp
  record.cpp
  serve_pty.cpp
  simulate.cpp
  svg_plot.cpp
  watch.cpp)
quatd_target_defaults(quatctl)
# Every command file parses CLI11, and most nlohmann/json and fmt, then generates the same inline
# functions of them: compiled in batches, each batch does that once. So names at file scope
# (anonymous namespaces) must differ between the files.
option(QUATD_QUATCTL_UNITY "Compile quatctl's files in batches (unity build)" ON)
set_target_properties(quatctl PROPERTIES UNITY_BUILD ${QUATD_QUATCTL_UNITY} UNITY_BUILD_BATCH_SIZE 8)
target_compile_definitions(quatctl PRIVATE QUATD_VERSION="${PROJECT_VERSION}")
target_link_libraries(quatctl PRIVATE quatd::fusion quatd::calibration quatd::daemon_config quatd::recording quatd::drivers quatd::sim
                                      quatd::client nlohmann_json::nlohmann_json CLI11::CLI11
                                      fmt::fmt)
install(TARGETS quatctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
