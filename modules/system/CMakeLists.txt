aeroptam_module(system
  PUBLIC_DEPS aeroptam::tracking aeroptam::mapping aeroptam::relocalisation aeroptam::map aeroptam::perception
  PRIVATE_DEPS yaml-cpp fmt::fmt)
