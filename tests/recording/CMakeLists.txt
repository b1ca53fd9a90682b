# SPDX-License-Identifier: MIT
quatd_test(recording_test SOURCES reader_test.cpp writer_test.cpp output_file_test.cpp
           LIBS quatd::recording)
