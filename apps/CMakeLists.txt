file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/aeroptam/*.cpp)
add_executable(aeroptam ${app_srcs})
target_link_libraries(aeroptam PRIVATE aeroptam_flags aeroptam::core aeroptam::io aeroptam::eval aeroptam::sim aeroptam::system aeroptam::lee
  aeroptam_opencv CLI11::CLI11 fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json yaml-cpp glog::glog)
set_target_properties(aeroptam PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
