aeroptam_module(eval
  PUBLIC_DEPS aeroptam::core aeroptam::io aeroptam::sim
  PRIVATE_DEPS aeroptam_opencv fmt::fmt nlohmann_json::nlohmann_json yaml-cpp)
