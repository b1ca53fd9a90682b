# SPDX-License-Identifier: MIT
# libFuzzer targets, one per parser (build with clang: scripts/fuzz.sh). Each has a seed corpus
# in corpus/<name>/; crashes found become regression tests in tests/.
function(quatd_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  quatd_target_defaults(${name})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
endfunction()

quatd_fuzzer(log_reader_fuzz SOURCES log_reader_fuzz.cpp LIBS quatd::recording)
quatd_fuzzer(witmotion_fuzz SOURCES witmotion_fuzz.cpp LIBS quatd::drivers)
quatd_fuzzer(imuf_fuzz SOURCES imuf_fuzz.cpp LIBS quatd::drivers)
quatd_fuzzer(imu_csv_fuzz SOURCES imu_csv_fuzz.cpp LIBS quatd::drivers)
quatd_fuzzer(command_fuzz SOURCES command_fuzz.cpp LIBS quatd::daemon)
quatd_fuzzer(config_fuzz SOURCES config_fuzz.cpp LIBS quatd::daemon)
quatd_fuzzer(source_uri_fuzz SOURCES source_uri_fuzz.cpp LIBS quatd::drivers)
quatd_fuzzer(filter_fuzz SOURCES filter_fuzz.cpp LIBS quatd::drivers)

# Regenerates the protocol seed corpora with the project's encoders (the output is committed):
#   build-fuzz/fuzz/make_fuzz_seeds fuzz/corpus
add_executable(make_fuzz_seeds make_seeds.cpp)
quatd_target_defaults(make_fuzz_seeds)
target_link_libraries(make_fuzz_seeds PRIVATE quatd::drivers)
