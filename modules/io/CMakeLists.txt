# io: calibration files, frame sources (folders, EuRoC, TUM, video, live), ground truth, output sinks.
# OpenCV is public: Frame (frame_source.hpp) carries cv::Mat images.
aeroptam_module(io
  PUBLIC_DEPS aeroptam::core aeroptam_opencv nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE_DEPS yaml-cpp fmt::fmt)
