aeroptam_module(relocalisation
  PUBLIC_DEPS aeroptam::map)
