aeroptam_module(image PUBLIC_DEPS aeroptam::core aeroptam_opencv)
