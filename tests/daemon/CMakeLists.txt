# SPDX-License-Identifier: MIT
quatd_test(daemon_unit_test
  SOURCES protocol_test.cpp frames_test.cpp history_test.cpp triggers_test.cpp decimator_test.cpp
          output_queue_test.cpp
          config_test.cpp control_policy_test.cpp calibration_test.cpp source_factory_test.cpp
          publisher_test.cpp listeners_test.cpp heading_test.cpp record_state_test.cpp
          redundancy_test.cpp deadline_timer_test.cpp
  LIBS quatd::daemon quatd::client quatd::sim nlohmann_json::nlohmann_json)
quatd_test(daemon_loop_test
  SOURCES daemon_loop_test.cpp daemon_sources_test.cpp daemon_shm_test.cpp
  LIBS quatd::daemon quatd::client quatd::sim_chips nlohmann_json::nlohmann_json Threads::Threads)
quatd_test(daemon_e2e_test
  SOURCES daemon_e2e_test.cpp daemon_files_test.cpp
  LIBS quatd::daemon quatd::client quatd::recording quatd_test_support
       nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(daemon_e2e_test PRIVATE QUATD_PATH="$<TARGET_FILE:quatd>"
                                                   QUATCTL_PATH="$<TARGET_FILE:quatctl>")
add_dependencies(daemon_e2e_test quatd quatctl)
quatd_test(daemon_fault_test
  SOURCES daemon_fault_test.cpp
  LIBS quatd::daemon quatd::client quatd_test_support nlohmann_json::nlohmann_json
       Threads::Threads)
target_compile_definitions(daemon_fault_test PRIVATE QUATD_PATH="$<TARGET_FILE:quatd>")
add_dependencies(daemon_fault_test quatd)
quatd_test(daemon_i2c_test
  SOURCES daemon_i2c_test.cpp
  LIBS quatd::client nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(daemon_i2c_test PRIVATE QUATD_PATH="$<TARGET_FILE:quatd>")
add_dependencies(daemon_i2c_test quatd)
quatd_test(daemon_spi_test
  SOURCES daemon_spi_test.cpp
  LIBS quatd::client nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(daemon_spi_test PRIVATE QUATD_PATH="$<TARGET_FILE:quatd>")
add_dependencies(daemon_spi_test quatd)
quatd_test(daemon_multi_test
  SOURCES daemon_multi_test.cpp
  LIBS quatd::client quatd_test_support nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(daemon_multi_test PRIVATE QUATD_PATH="$<TARGET_FILE:quatd>"
                                                     QUATCTL_PATH="$<TARGET_FILE:quatctl>")
add_dependencies(daemon_multi_test quatd quatctl)
