aeroptam_module(tracking
  PUBLIC_DEPS aeroptam::map aeroptam::geometry aeroptam::fast
  PRIVATE_DEPS aeroptam_opencv fmt::fmt)
