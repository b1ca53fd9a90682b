# SPDX-License-Identifier: MIT
# Fuzz targets, one per parser, and one over the filter. Each has a seed corpus in
# corpus/<name>/, which also keeps every input that once found a defect.
# With QUATD_BUILD_FUZZERS (clang) they are libFuzzer programs (scripts/fuzz.sh runs them
# briefly, bench/fuzz-long.sh for CPU hours). Otherwise, in a tree with tests, the same targets
# are linked with replay_main.cpp, which runs each file once: any compiler builds them, and
# the test suite replays every corpus (Fuzz.<name>.CorpusReplays).
if(NOT QUATD_BUILD_FUZZERS)
  add_library(quatd_fuzz_replay OBJECT replay_main.cpp)
  quatd_target_defaults(quatd_fuzz_replay)
endif()
function(quatd_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  string(REGEX REPLACE "_fuzz$" "" corpus ${name})
  if(QUATD_BUILD_FUZZERS)
    add_executable(${name} ${ARG_SOURCES})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    # -runs=0: run the corpus once and stop, instead of fuzzing from it.
    set(replay_args -runs=0)
  else()
    add_executable(${name} ${ARG_SOURCES} $<TARGET_OBJECTS:quatd_fuzz_replay>)
    set(replay_args)
  endif()
  quatd_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  if(QUATD_BUILD_TESTS)
    add_test(NAME Fuzz.${corpus}.CorpusReplays
             COMMAND ${name} ${replay_args} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
    set_tests_properties(Fuzz.${corpus}.CorpusReplays PROPERTIES TIMEOUT 120)
  endif()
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
if(QUATD_BUILD_FUZZERS)
  add_executable(make_fuzz_seeds make_seeds.cpp)
  quatd_target_defaults(make_fuzz_seeds)
  target_link_libraries(make_fuzz_seeds PRIVATE quatd::drivers)
endif()
