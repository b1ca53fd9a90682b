# SPDX-License-Identifier: MIT
# The service unit's sandbox checked offline against what quatd really does (strace). Not in a
# sanitizer build: the sanitizers' runtime makes system calls of its own that the service
# binary does not.
find_package(Python3 COMPONENTS Interpreter)
find_program(QUATD_STRACE strace)
find_program(QUATD_SYSTEMD_ANALYZE systemd-analyze)
if(Python3_Interpreter_FOUND AND QUATD_STRACE AND QUATD_SYSTEMD_ANALYZE AND NOT QUATD_SANITIZE)
  add_test(NAME Systemd.UnitSandboxAllowsEverythingQuatdDoes
           COMMAND ${Python3_EXECUTABLE} -m unittest -v test_unit_sandbox
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(Systemd.UnitSandboxAllowsEverythingQuatdDoes PROPERTIES
    TIMEOUT 180
    ENVIRONMENT "QUATD_PATH=$<TARGET_FILE:quatd>;QUATCTL_PATH=$<TARGET_FILE:quatctl>;QUATD_SOURCE_DIR=${CMAKE_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
  # The exposure score of `systemd-analyze security` (1.3 when this was written) must not rise
  # above 2.0; --threshold counts in tenths (it fails at 12 and passes at 13 for 1.3).
  add_test(NAME Systemd.UnitExposureScoreIsAtMostTwo
           COMMAND ${QUATD_SYSTEMD_ANALYZE} security --offline=yes --threshold=20
                   ${CMAKE_SOURCE_DIR}/daemon/systemd/quatd.service)
elseif(NOT QUATD_SANITIZE)
  message(WARNING "strace, systemd-analyze or python3 missing: the unit sandbox test is not built "
                  "(scripts/install-deps.sh installs them)")
endif()
# quatd and its package under a booted systemd 252 in a systemd-nspawn container
# (booted_test.sh). Exit 77 (skipped, with a loud message) where this machine cannot boot a
# container; with CI=true that is a failure. Not in a sanitizer build, like the tests above.
if(NOT QUATD_SANITIZE AND QUATD_DPKG_SHLIBDEPS)
  add_test(NAME Systemd.BootedServiceAndPackage
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/booted_test.sh ${CMAKE_BINARY_DIR}
                   ${CMAKE_BINARY_DIR}/test-package)
  set_tests_properties(Systemd.BootedServiceAndPackage PROPERTIES
    TIMEOUT 600 SKIP_RETURN_CODE 77 FIXTURES_REQUIRED QuatdPackage LABELS booted)
endif()
