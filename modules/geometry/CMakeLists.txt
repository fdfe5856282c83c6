# Multi-view geometry on plain data (bearings, poses, points): two-view initialisation,
# triangulation, bundle adjustment and PnP. Ceres and OpenCV stay private: no public header
# includes them. The tests also include src/ (the Ceres cost function and pose manifold, whose
# Jacobians they check against numeric differentiation).
aeroptam_module(geometry
  PUBLIC_DEPS aeroptam::core
  PRIVATE_DEPS aeroptam_opencv Ceres::ceres
  TEST_DEPS aeroptam_opencv Ceres::ceres)
if(TARGET aeroptam_geometry_tests)
  target_include_directories(aeroptam_geometry_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
endif()
