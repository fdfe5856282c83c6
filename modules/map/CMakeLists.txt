aeroptam_module(map
  PUBLIC_DEPS aeroptam::core aeroptam::image Threads::Threads)
