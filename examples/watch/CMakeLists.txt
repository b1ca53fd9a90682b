# SPDX-License-Identifier: MIT
add_executable(watch watch.cpp)
target_compile_features(watch PRIVATE cxx_std_20)
target_link_libraries(watch PRIVATE quatd::client)
