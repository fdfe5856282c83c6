aeroptam_module(core
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS aeroptam_opencv
  TEST_DEPS aeroptam_opencv)
