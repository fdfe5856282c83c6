# perception: obstacles and warnings from a map point snapshot and the tracked pose (paper III.B),
# JSON outputs, MAVLink 2 output. Depends on core only (plain data in, no map/tracking types);
# nanoflann stays private (hidden behind kdtree.hpp).
aeroptam_module(perception
  PUBLIC_DEPS aeroptam::core nlohmann_json::nlohmann_json
  PRIVATE_DEPS nanoflann::nanoflann)

# MAVLink decode test: a C++ program writes MAVLink frames (file + UDP to 127.0.0.1) with the
# values it meant to send; a Node script decodes them with an independent implementation
# (npm node-mavlink) and compares every field. Skips (exit 77) when node/npm are missing.
if(AEROPTAM_BUILD_TESTS)
  set(_mav_dir ${CMAKE_SOURCE_DIR}/tests/integration/mavlink)
  if(EXISTS ${_mav_dir}/write_frames.cpp)
    add_executable(aeroptam_mavlink_write_frames ${_mav_dir}/write_frames.cpp)
    target_link_libraries(aeroptam_mavlink_write_frames PRIVATE aeroptam_perception aeroptam_flags
      nlohmann_json::nlohmann_json)
    add_test(NAME perception.mavlink_decode
      COMMAND ${CMAKE_SOURCE_DIR}/tests/integration/mavlink_decode_test.sh
              $<TARGET_FILE:aeroptam_mavlink_write_frames> ${CMAKE_CURRENT_BINARY_DIR}/mavlink_decode)
    set_tests_properties(perception.mavlink_decode PROPERTIES
      LABELS "integration;perception;mavlink" SKIP_RETURN_CODE 77 TIMEOUT 300)
  endif()
endif()
