# SPDX-License-Identifier: MIT
# Google Benchmark programs. They are not tests: run them through scripts/bench.sh, which
# prints the figures the docs quote.
function(quatd_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  quatd_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE QUATD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()

quatd_benchmark(log_reader_bench SOURCES log_reader_bench.cpp LIBS quatd::recording)
quatd_benchmark(protocol_parse_bench SOURCES protocol_parse_bench.cpp
                 LIBS quatd::drivers quatd::recording)
quatd_benchmark(sim_bench SOURCES sim_bench.cpp LIBS quatd::sim)
quatd_benchmark(fusion_bench SOURCES fusion_bench.cpp LIBS quatd::fusion quatd::recording)
quatd_benchmark(shm_ring_bench SOURCES shm_ring_bench.cpp LIBS quatd::client)

# Not a Google Benchmark: many clients at once for scripts/bench-load.sh and bench-soak.sh.
add_executable(quatd_load_client load_client.cpp)
quatd_target_defaults(quatd_load_client)
target_link_libraries(quatd_load_client PRIVATE quatd::client nlohmann_json::nlohmann_json)

add_executable(daemon_latency_bench daemon_latency_bench.cpp)
quatd_target_defaults(daemon_latency_bench)
target_link_libraries(daemon_latency_bench PRIVATE quatd::client fmt::fmt Threads::Threads)
target_compile_definitions(daemon_latency_bench PRIVATE QUATD_PATH="$<TARGET_FILE:quatd>")
add_dependencies(daemon_latency_bench quatd)

# Not a Google Benchmark: quatd on an emulated serial device vs a bare relay (bench/serial-fanout.sh).
add_executable(serial_fanout_bench serial_fanout_bench.cpp)
quatd_target_defaults(serial_fanout_bench)
target_link_libraries(serial_fanout_bench PRIVATE quatd::client quatd::drivers fmt::fmt
                                                  Threads::Threads util)
target_compile_definitions(serial_fanout_bench PRIVATE QUATD_PATH="$<TARGET_FILE:quatd>")
add_dependencies(serial_fanout_bench quatd)

# quatd-mqtt's CPU and added latency (bench/mqtt-bridge.sh); needs the mosquitto broker.
if(TARGET quatd-mqtt)
  find_program(QUATD_BENCH_MOSQUITTO mosquitto PATHS /usr/sbin NO_DEFAULT_PATH)
  add_executable(mqtt_bridge_bench mqtt_bridge_bench.cpp)
  quatd_target_defaults(mqtt_bridge_bench)
  target_link_libraries(mqtt_bridge_bench PRIVATE quatd::client fmt::fmt nlohmann_json::nlohmann_json
                                                  PkgConfig::LIBMOSQUITTO Threads::Threads)
  target_compile_definitions(mqtt_bridge_bench PRIVATE QUATD_PATH="$<TARGET_FILE:quatd>"
                             QUATD_MQTT_PATH="$<TARGET_FILE:quatd-mqtt>"
                             QUATD_MOSQUITTO_PATH="${QUATD_BENCH_MOSQUITTO}")
  add_dependencies(mqtt_bridge_bench quatd quatd-mqtt)
endif()
# Not a Google Benchmark: the latency quatd-ros2 adds, for bench/ros2-bridge.sh.
add_executable(ros2_latency ros2_latency.cpp)
quatd_target_defaults(ros2_latency)
target_link_libraries(ros2_latency PRIVATE quatd_ros2_types quatd::client fmt::fmt Threads::Threads)
