# SPDX-License-Identifier: MIT
quatd_test(fusion_math_test
  SOURCES quaternion_test.cpp rotation_test.cpp lecture_note_errors_test.cpp error_metrics_test.cpp
          param_table_test.cpp
  LIBS quatd::fusion)
quatd_test(fusion_filter_test
  SOURCES filter_test.cpp filter_input_test.cpp low_pass_test.cpp broad_excerpt_test.cpp
          speed_aiding_test.cpp mag_calibrator_test.cpp
  LIBS quatd::fusion quatd::recording)
quatd_test(fusion_uncertainty_test
  SOURCES uncertainty_test.cpp
  LIBS quatd::fusion quatd::recording quatd::sim)
