# SPDX-License-Identifier: MIT
# quatd::daemon (loop, pipeline, publisher, protocol) and the quatd executable, over
# quatd::daemon_config (the configuration and calibration files and their checks, which
# quatctl reads too without the rest of the daemon).
quatd_library(daemon_config
  SOURCES src/calibration.cpp src/config.cpp src/frames.cpp
  PUBLIC_DEPS quatd::drivers quatd::fusion
  PRIVATE_DEPS fmt::fmt tomlplusplus::tomlplusplus)
quatd_library(daemon
  SOURCES
    src/bias_store.cpp
    src/command_line.cpp
    src/control_policy.cpp
    src/daemon.cpp
    src/decimator.cpp
    src/event_loop.cpp
    src/listeners.cpp
    src/log_limiter.cpp
    src/logging.cpp
    src/notifier.cpp
    src/output_queue.cpp
    src/pipeline.cpp
    src/protocol.cpp
    src/publisher.cpp
    src/source_factory.cpp
  PUBLIC_DEPS quatd::daemon_config quatd::drivers quatd::fusion quatd::client spdlog::spdlog nlohmann_json::nlohmann_json
              CLI11::CLI11 tl::expected
  PRIVATE_DEPS quatd::recording fmt::fmt tomlplusplus::tomlplusplus PkgConfig::LIBSYSTEMD)

add_executable(quatd main.cpp)
quatd_target_defaults(quatd)
target_compile_definitions(quatd PRIVATE QUATD_VERSION="${PROJECT_VERSION}")
target_link_libraries(quatd PRIVATE quatd::daemon quatd::sim quatd::sim_i2c quatd::recording fmt::fmt)

install(TARGETS quatd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
# The unit names the installed paths of this build (/usr/sbin/quatd and /etc/quatd for the
# Debian package, /usr/local/... for a default `cmake --install`).
file(READ systemd/quatd.service _quatd_unit)
string(REPLACE "/usr/sbin/quatd" "${CMAKE_INSTALL_FULL_SBINDIR}/quatd" _quatd_unit "${_quatd_unit}")
string(REPLACE "/etc/quatd/" "${CMAKE_INSTALL_FULL_SYSCONFDIR}/quatd/" _quatd_unit "${_quatd_unit}")
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/quatd.service CONTENT "${_quatd_unit}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS systemd/quatd.service)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/quatd.service systemd/quatd.socket
        DESTINATION lib/systemd/system)
install(FILES systemd/quatd.sysusers DESTINATION lib/sysusers.d
        RENAME quatd.conf)
install(FILES quatd.toml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/quatd)
