# SPDX-License-Identifier: MIT
quatd_test(recording_test SOURCES reader_test.cpp writer_test.cpp output_file_test.cpp
           fast_decimal_test.cpp shortest_double_test.cpp LIBS quatd::recording fmt::fmt)
# The one-pass number reader is private to the library (recording/src).
target_include_directories(recording_test PRIVATE ${CMAKE_SOURCE_DIR}/recording/src)
