aeroptam_module(sim
  PUBLIC_DEPS aeroptam::core aeroptam_opencv
  PRIVATE_DEPS yaml-cpp fmt::fmt)
# The built-in scenes live in the source tree's config/ (config_dir() also looks next to the
# executable and in $AEROPTAM_CONFIG_DIR first).
target_compile_definitions(aeroptam_sim PRIVATE AEROPTAM_CONFIG_DIR="${CMAKE_SOURCE_DIR}/config")
if(TARGET aeroptam_sim_tests)
  target_link_libraries(aeroptam_sim_tests PRIVATE fmt::fmt yaml-cpp)
endif()
