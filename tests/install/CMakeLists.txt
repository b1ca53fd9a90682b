# SPDX-License-Identifier: MIT
add_test(NAME Install.ExamplesBuildAgainstTheInstalledPackage
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(Install.ExamplesBuildAgainstTheInstalledPackage PROPERTIES TIMEOUT 300)
# The Debian package built from this tree (the booted-systemd test installs it).
find_program(QUATD_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(QUATD_DPKG_SHLIBDEPS)
  add_test(NAME Install.PackageDependsCoverEveryLinkedLibrary
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${CMAKE_BINARY_DIR}
                   ${CMAKE_BINARY_DIR}/test-package)
  set_tests_properties(Install.PackageDependsCoverEveryLinkedLibrary PROPERTIES
    TIMEOUT 300 FIXTURES_SETUP QuatdPackage)
else()
  message(WARNING "dpkg-shlibdeps missing: the package test is not built "
                  "(scripts/install-deps.sh installs dpkg-dev)")
endif()
