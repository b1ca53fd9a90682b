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
