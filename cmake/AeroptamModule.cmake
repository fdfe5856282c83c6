# One compile-flags target for all our code (STYLE.md: mixed -march flags crash Eigen code).
add_library(aeroptam_flags INTERFACE)
# -ffp-contract=off: no fused multiply-adds where the target has them (aarch64, -march builds), so
# that results are the same on every machine and code that repeats a computation to get the same
# bits (the corner search's circle test, the pose update's normal matrix) gets them.
target_compile_options(aeroptam_flags INTERFACE -Wall -Wextra -Wpedantic -Werror -Wno-psabi -ffp-contract=off)
target_compile_features(aeroptam_flags INTERFACE cxx_std_20)
if(AEROPTAM_SANITIZE)
  string(REPLACE ";" "," _san "${AEROPTAM_SANITIZE}")
  # GCC 12 reports false -Wmaybe-uninitialized inside libstdc++ (std::variant moves, <regex>) when
  # the sanitizers instrument -O2 code; the Release build keeps the warning as an error.
  target_compile_options(aeroptam_flags INTERFACE -fsanitize=${_san} -fno-omit-frame-pointer -fno-sanitize-recover=undefined
    -Wno-maybe-uninitialized)
  target_link_options(aeroptam_flags INTERFACE -fsanitize=${_san})
endif()

# aeroptam_module(NAME
#   [PUBLIC_DEPS targets...]   dependencies that appear in our public headers
#   [PRIVATE_DEPS targets...]  dependencies used only in sources
#   [TEST_DEPS targets...])    extra dependencies of the module's tests
# Builds aeroptam_<NAME> from modules/<NAME>/src/*.cpp with headers in include/aeroptam/<NAME>/,
# and one GoogleTest executable aeroptam_<NAME>_tests from modules/<NAME>/tests/*_test.cpp.
function(aeroptam_module name)
  cmake_parse_arguments(M "" "" "PUBLIC_DEPS;PRIVATE_DEPS;TEST_DEPS" ${ARGN})
  set(target aeroptam_${name})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  if(srcs)
    add_library(${target} STATIC ${srcs})
    target_include_directories(${target} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(${target} PUBLIC ${M_PUBLIC_DEPS} PRIVATE aeroptam_flags ${M_PRIVATE_DEPS})
  else()  # header-only module (or one not written yet)
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(${target} INTERFACE ${M_PUBLIC_DEPS})
  endif()
  add_library(aeroptam::${name} ALIAS ${target})
  if(AEROPTAM_BUILD_TESTS)
    file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*_test.cpp)
    if(tests)
      add_executable(${target}_tests ${tests})
      target_link_libraries(${target}_tests PRIVATE ${target} aeroptam_flags aeroptam_test_support
        ${M_TEST_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
      gtest_discover_tests(${target}_tests
        DISCOVERY_TIMEOUT 60
        PROPERTIES LABELS "unit" ENVIRONMENT "AEROPTAM_DATA_DIR=${AEROPTAM_DATA_DIR}")
    endif()
  endif()
endfunction()
