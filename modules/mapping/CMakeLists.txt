aeroptam_module(mapping
  PUBLIC_DEPS aeroptam::map Threads::Threads
  PRIVATE_DEPS aeroptam::geometry fmt::fmt)
