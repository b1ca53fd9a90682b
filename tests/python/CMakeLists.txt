# SPDX-License-Identifier: MIT
# The Python client (client/python) against a live quatd, with the standard library's unittest.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME Python.QuatdClientAgainstALiveDaemon
           COMMAND ${Python3_EXECUTABLE} -m unittest -v test_quatd_client
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(Python.QuatdClientAgainstALiveDaemon PROPERTIES
    TIMEOUT 180
    ENVIRONMENT "QUATD_PATH=$<TARGET_FILE:quatd>;QUATD_SOURCE_DIR=${CMAKE_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()
