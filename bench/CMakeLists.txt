# Google Benchmark micro-benchmarks: every bench/<name>_bench.cpp becomes its own executable
# aeroptam_<name>_bench, linked with Google Benchmark and every aeroptam module that exists.
# Add a benchmark by dropping a *_bench.cpp file here; nothing else to edit.
set(AEROPTAM_BENCH_MODULES core image geometry fast map tracking mapping relocalisation perception lee system io eval sim)
set(_bench_libs)
foreach(m ${AEROPTAM_BENCH_MODULES})
  if(TARGET aeroptam_${m})
    list(APPEND _bench_libs aeroptam::${m})
  endif()
endforeach()

file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${bench_srcs})
  get_filename_component(stem ${src} NAME_WE)
  add_executable(aeroptam_${stem} ${src})
  target_link_libraries(aeroptam_${stem} PRIVATE aeroptam_flags ${_bench_libs} aeroptam_opencv benchmark::benchmark glog::glog)
  target_compile_definitions(aeroptam_${stem} PRIVATE
    AEROPTAM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" AEROPTAM_DATA_DIR="${AEROPTAM_DATA_DIR}")
  set_target_properties(aeroptam_${stem} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endforeach()
