# Cross-module integration tests and real-data tests. Unit tests live with their module.

# aeroptam_test(NAME SOURCES files... DEPS targets... LABELS labels...)
# One GoogleTest executable; each test case becomes a ctest test with the given labels.
# Tests that read ../shared/data must carry the label "realdata".
function(aeroptam_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE aeroptam_flags aeroptam_test_support ${T_DEPS}
    GTest::gtest GTest::gmock GTest::gtest_main)
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${T_LABELS}"
               ENVIRONMENT "AEROPTAM_DATA_DIR=${AEROPTAM_DATA_DIR}"
               SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endfunction()

file(GLOB realdata_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/realdata/*_test.cpp)
if(realdata_tests)
  aeroptam_test(aeroptam_realdata_tests SOURCES ${realdata_tests}
    DEPS aeroptam::io aeroptam::eval aeroptam::system aeroptam_opencv yaml-cpp LABELS "realdata")
endif()

file(GLOB integration_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cpp)
if(integration_tests)
  aeroptam_test(aeroptam_integration_tests SOURCES ${integration_tests}
    DEPS aeroptam::io aeroptam::eval aeroptam::sim aeroptam::system aeroptam_opencv LABELS "integration")
  add_dependencies(aeroptam_integration_tests aeroptam)
endif()

# The ground station in a real browser: Playwright (playwright-core from npm) drives Debian's
# chromium against `aeroptam run --serve` on a short simulated approach flight. Skips (77) with a
# message when /usr/bin/chromium is missing (`make test` installs it).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/web/run_station_test.sh)
  add_test(NAME station.browser
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/web/run_station_test.sh $<TARGET_FILE:aeroptam> ${CMAKE_CURRENT_BINARY_DIR}/station_browser)
  # Real-time playback watched by a live browser: with another test on the second core the page
  # can miss a short warning (seen twice under ctest -j2 in session 10): it runs alone.
  set_tests_properties(station.browser PROPERTIES LABELS "integration" SKIP_RETURN_CODE 77 TIMEOUT 400 RUN_SERIAL TRUE)
endif()
