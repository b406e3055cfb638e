# Benchmarks: accuracy and speed measurements written to benchmarks/RESULTS.md.
# They are built with the project but never run by ctest.
add_executable(opencv_corner_accuracy opencv_corner_accuracy.cc)
target_link_libraries(opencv_corner_accuracy PRIVATE
  monotag::synth monotag::frontend opencv_core opencv_aruco monotag_warnings)

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(render_benchmark render_benchmark.cc)
  target_link_libraries(render_benchmark PRIVATE monotag::synth benchmark::benchmark monotag_warnings)
endif()

add_executable(detector_benchmark detector_benchmark.cc)
target_link_libraries(detector_benchmark PRIVATE
  monotag::plugins monotag::synth monotag::frontend monotag_warnings)

add_executable(orb_benchmark orb_benchmark.cc)
target_link_libraries(orb_benchmark PRIVATE monotag::frontend monotag::synth opencv_core opencv_features2d monotag_warnings)

add_executable(place_recognition_benchmark place_recognition_benchmark.cc)
target_link_libraries(place_recognition_benchmark PRIVATE monotag::tracker monotag::synth monotag::frontend monotag_warnings)
