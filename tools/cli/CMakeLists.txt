# The `monotag` command line.
add_executable(monotag
  main.cc
  bench_command.cc
  bench_suite.cc
  calib_command.cc
  config_command.cc
  detect_command.cc
  detection_drawing.cc
  eval_command.cc
  export_command.cc
  id_list.cc
  print_command.cc
  run_command.cc
  shell.cc
  batch_command.cc
  synth_command.cc
  trajectory_plot.cc
  video_sink.cc
  replay_command.cc
  report_command.cc
  replay_drawing.cc
)
# `monotag report` draws with this script (Debian's python3-matplotlib).
target_compile_definitions(monotag PRIVATE
  MONOTAG_REPORT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/report/monotag_report.py")
target_link_libraries(monotag PRIVATE
  monotag::core monotag::frontend monotag::backend monotag::plugins monotag::tracker monotag::synth monotag::eval
  monotag::run monotag::calib monotag::export
  CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json
  opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio monotag_warnings)
# tcmalloc for the CLI: every keyframe builds and frees Ceres problems of ~20k residual
# blocks, and glibc's allocator took ~8 % of a run; the output is the same byte for byte
# (benchmarks/RESULTS.md). Linked even where the linker drops unreferenced libraries: it
# replaces malloc, nothing calls it by name.
# Off for sanitized builds: AddressSanitizer brings its own allocator.
option(MONOTAG_WITH_TCMALLOC "Link tcmalloc_minimal into the monotag CLI when found" ON)
if(MONOTAG_WITH_TCMALLOC)
  find_library(MONOTAG_TCMALLOC NAMES tcmalloc_minimal)
endif()
if(MONOTAG_TCMALLOC)
  target_link_libraries(monotag PRIVATE "-Wl,--push-state,--no-as-needed" ${MONOTAG_TCMALLOC} "-Wl,--pop-state")
else()
  message(STATUS "tcmalloc_minimal not linked: the monotag CLI uses the C library's allocator")
endif()
