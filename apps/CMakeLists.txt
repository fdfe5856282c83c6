file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/aeroptam/*.cpp)
add_executable(aeroptam ${app_srcs})
target_link_libraries(aeroptam PRIVATE aeroptam_flags aeroptam::core aeroptam::io aeroptam::eval aeroptam::sim aeroptam::system aeroptam::lee aeroptam::station aeroptam::report
  aeroptam_opencv CLI11::CLI11 fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json yaml-cpp glog::glog)
set_target_properties(aeroptam PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# The ground station's page, with three.js and uPlot from npm, copied next to the binary
# (share/aeroptam/web, found by `aeroptam run --serve`).
add_custom_target(aeroptam_web ALL
  COMMAND ${CMAKE_SOURCE_DIR}/scripts/build-web.sh ${CMAKE_SOURCE_DIR}/web ${CMAKE_BINARY_DIR}/share/aeroptam/web
  COMMENT "Ground station page -> share/aeroptam/web"
  VERBATIM)
add_dependencies(aeroptam aeroptam_web)
