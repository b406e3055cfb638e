# synth: the synthetic ground-truth renderer behind `monotag synth`.
add_library(monotag_synth
  src/motion.cc
  src/recording_writer.cc
  src/renderer.cc
  src/scenarios.cc
  src/scene.cc
  src/scene_json.cc
  src/texture.cc
)
add_library(monotag::synth ALIAS monotag_synth)
target_include_directories(monotag_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_synth
  PUBLIC monotag::core
  PRIVATE monotag::frontend opencv_core opencv_imgproc opencv_imgcodecs Threads::Threads
          monotag_warnings)
