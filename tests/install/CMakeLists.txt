# SPDX-License-Identifier: MIT
add_test(NAME Install.ExamplesBuildAgainstTheInstalledPackage
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(Install.ExamplesBuildAgainstTheInstalledPackage PROPERTIES TIMEOUT 300)
