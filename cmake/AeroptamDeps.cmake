# Third-party dependencies, all from Debian 12 packages (scripts/install-deps.sh installs them).
# Every imported target is marked SYSTEM so that its headers never trip our -Werror.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB IMPORTED_TARGET cpp-httplib)

# Debian's split OpenCV -dev packages ship the libraries and headers but the CMake config file only
# comes with the libopencv-dev meta package (which drags in every contrib module). We import the six
# modules we use by hand.
set(AEROPTAM_OPENCV_MODULES core imgproc features2d calib3d imgcodecs videoio video flann)
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(m ${AEROPTAM_OPENCV_MODULES})
  find_library(OPENCV_${m}_LIBRARY opencv_${m} REQUIRED)
  add_library(opencv::${m} SHARED IMPORTED)
  set_target_properties(opencv::${m} PROPERTIES
    IMPORTED_LOCATION "${OPENCV_${m}_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${OPENCV_INCLUDE_DIR}")
endforeach()
add_library(aeroptam_opencv INTERFACE)
target_link_libraries(aeroptam_opencv INTERFACE
  opencv::core opencv::imgproc opencv::features2d opencv::calib3d opencv::imgcodecs opencv::videoio opencv::video opencv::flann)
target_include_directories(aeroptam_opencv SYSTEM INTERFACE "${OPENCV_INCLUDE_DIR}")

if(AEROPTAM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(AEROPTAM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# Treat every imported target's headers as system headers.
foreach(t Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt spdlog::spdlog
          Ceres::ceres ceres nanoflann::nanoflann GTest::gtest GTest::gtest_main GTest::gmock benchmark::benchmark)
  if(TARGET ${t})
    get_target_property(_aliased ${t} ALIASED_TARGET)
    if(_aliased)
      set(t ${_aliased})
    endif()
    get_target_property(_inc ${t} INTERFACE_INCLUDE_DIRECTORIES)
    if(_inc)
      set_target_properties(${t} PROPERTIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${_inc}")
    endif()
  endif()
endforeach()
