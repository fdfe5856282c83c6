aeroptam_module(fast PUBLIC_DEPS aeroptam::image)
