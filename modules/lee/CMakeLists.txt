# lee: the Lee et al. (2011) obstacle baseline on image pairs -- MOPS (from scratch) and SIFT
# (OpenCV) features in two threads, homography-based two-view geometry, outlines and the
# |D_M - D_S| obstacle type -- and its contour variant (Canny + Suzuki-Abe contours). Produces
# obstacles in the perception module's Obstacle type and offers an ObstacleDetector adapter, so
# the evaluation treats it like the map-based detectors.
aeroptam_module(lee
  PUBLIC_DEPS aeroptam::core aeroptam_opencv aeroptam::perception
  PRIVATE_DEPS fmt::fmt Threads::Threads)
