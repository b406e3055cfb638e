# run: `monotag run` as a library: the run configuration, the marker front end with its
# observation cache, the one frame loop, and the modes (full, orb, markers).
add_library(monotag_run
  src/marker_front_end.cc
  src/marker_run.cc
  src/observation_cache.cc
  src/progress.cc
  src/run_common.cc
  src/run_config.cc
  src/run_pipeline.cc
  src/slam_run.cc
)
add_library(monotag::run ALIAS monotag_run)
target_include_directories(monotag_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_run
  PUBLIC monotag::core monotag::frontend monotag::tracker nlohmann_json::nlohmann_json
  PRIVATE monotag::output monotag::plugins spdlog::spdlog Threads::Threads monotag_warnings)
