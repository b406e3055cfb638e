# The `monotag` command line.
add_executable(monotag
  main.cc
  detect_command.cc
  detection_drawing.cc
  eval_command.cc
  frame_record.cc
  marker_front_end.cc
  marker_run.cc
  observation_cache.cc
  progress.cc
  run_command.cc
  run_common.cc
  run_config.cc
  slam_run.cc
  synth_command.cc
  trajectory_plot.cc
)
target_link_libraries(monotag PRIVATE
  monotag::core monotag::frontend monotag::backend monotag::plugins monotag::tracker monotag::synth monotag::eval
  CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json
  opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio monotag_warnings)
