# SPDX-License-Identifier: MIT
# quatd::daemon (loop, pipeline, publisher, protocol) and the quatd executable, over
# quatd::daemon_config (the configuration and calibration files and their checks, which
# quatctl reads too without the rest of the daemon).
quatd_library(daemon_config
  SOURCES src/calibration.cpp src/config.cpp src/frames.cpp
  PUBLIC_DEPS quatd::drivers quatd::fusion
  PRIVATE_DEPS quatd::recording fmt::fmt tomlplusplus::tomlplusplus)
quatd_library(daemon
  SOURCES
    src/bias_store.cpp
    src/command_line.cpp
    src/control_policy.cpp
    src/daemon.cpp
    src/deadline_timer.cpp
    src/decimator.cpp
    src/event_loop.cpp
    src/history.cpp
    src/triggers.cpp
    src/listeners.cpp
    src/log_limiter.cpp
    src/logging.cpp
    src/notifier.cpp
    src/output_queue.cpp
    src/pipeline.cpp
    src/protocol.cpp
    src/publisher.cpp
    src/redundancy.cpp
    src/source_factory.cpp
    src/time_keeping.cpp
    src/validity.cpp
  PUBLIC_DEPS quatd::daemon_config quatd::drivers quatd::fusion quatd::client spdlog::spdlog nlohmann_json::nlohmann_json
              CLI11::CLI11 tl::expected
  PRIVATE_DEPS quatd::recording fmt::fmt tomlplusplus::tomlplusplus PkgConfig::LIBSYSTEMD)

add_executable(quatd main.cpp)
quatd_target_defaults(quatd)
target_compile_definitions(quatd PRIVATE QUATD_VERSION="${PROJECT_VERSION}")
target_link_libraries(quatd PRIVATE quatd::daemon quatd::sim quatd::sim_i2c quatd::recording fmt::fmt)

install(TARGETS quatd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
# The service unit, the configuration and the Python client go where the install-time prefix
# says (cmake/QuatdInstallSystemFiles.cmake): `cmake --install build --prefix /usr` gives a unit
# starting /usr/sbin/quatd with /etc/quatd/quatd.toml whatever the prefix of configure time.
# The Debian python3's X.Y, for the module's place under a prefix other than /usr.
find_program(QUATD_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(_quatd_python_version "")
if(QUATD_SYSTEM_PYTHON3)
  execute_process(COMMAND ${QUATD_SYSTEM_PYTHON3} -c
                          "import sys; print('%d.%d' % sys.version_info[:2])"
                  OUTPUT_VARIABLE _quatd_python_version OUTPUT_STRIP_TRAILING_WHITESPACE
                  ERROR_QUIET)
endif()
install(CODE "
  set(QUATD_UNIT_TEMPLATE \"${CMAKE_CURRENT_SOURCE_DIR}/systemd/quatd.service\")
  set(QUATD_CONFIG_FILE \"${CMAKE_CURRENT_SOURCE_DIR}/quatd.toml\")
  set(QUATD_PYTHON_MODULE \"${PROJECT_SOURCE_DIR}/client/python/quatd_client.py\")
  set(QUATD_PYTHON_VERSION \"${_quatd_python_version}\")
  set(QUATD_SBINDIR \"${CMAKE_INSTALL_SBINDIR}\")
  set(QUATD_SYSCONFDIR \"${CMAKE_INSTALL_SYSCONFDIR}\")
  set(QUATD_STAGING_DIR \"${CMAKE_CURRENT_BINARY_DIR}/install-time\")")
install(SCRIPT ${PROJECT_SOURCE_DIR}/cmake/QuatdInstallSystemFiles.cmake)
install(FILES systemd/quatd.socket DESTINATION lib/systemd/system)
install(FILES systemd/quatd.sysusers DESTINATION lib/sysusers.d
        RENAME quatd.conf)
