# SPDX-License-Identifier: MIT
quatd_test(quatctl_cli_test
  SOURCES
    allan_cli_test.cpp
    calibrate_cli_test.cpp
    eval_cli_test.cpp
    fuse_cli_test.cpp
    plot_cli_test.cpp
    simulate_cli_test.cpp
  LIBS quatd::recording quatd_test_support nlohmann_json::nlohmann_json)
target_compile_definitions(quatctl_cli_test PRIVATE QUATCTL_PATH="$<TARGET_FILE:quatctl>")
add_dependencies(quatctl_cli_test quatctl)

quatd_test(svg_plot_test SOURCES svg_plot_test.cpp ${CMAKE_SOURCE_DIR}/quatctl/svg_plot.cpp
           LIBS fmt::fmt)
target_include_directories(svg_plot_test PRIVATE ${CMAKE_SOURCE_DIR}/quatctl)

quatd_test(quatctl_client_cli_test
  SOURCES client_cli_test.cpp calibrate_live_cli_test.cpp
  LIBS quatd::recording quatd_test_support nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(quatctl_client_cli_test PRIVATE QUATCTL_PATH="$<TARGET_FILE:quatctl>"
                                                           QUATD_PATH="$<TARGET_FILE:quatd>")
add_dependencies(quatctl_client_cli_test quatctl quatd)

quatd_test(allan_deviation_test SOURCES allan_deviation_test.cpp
           ${CMAKE_SOURCE_DIR}/quatctl/allan_deviation.cpp LIBS quatd::sim)
target_include_directories(allan_deviation_test PRIVATE ${CMAKE_SOURCE_DIR}/quatctl)
