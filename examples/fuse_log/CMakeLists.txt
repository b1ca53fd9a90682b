# SPDX-License-Identifier: MIT
add_executable(fuse_log fuse_log.cpp)
target_compile_features(fuse_log PRIVATE cxx_std_20)
target_link_libraries(fuse_log PRIVATE quatd::recording quatd::fusion)
