# SPDX-License-Identifier: MIT
quatd_test(sim_test
  SOURCES replay_source_test.cpp generator_test.cpp sim_source_test.cpp sim_fusion_test.cpp
          vehicle_fusion_test.cpp
  LIBS quatd::sim)
quatd_test(sim_i2c_test
  SOURCES chip_sim_source_test.cpp
  LIBS quatd::sim_i2c spdlog::spdlog)
