# output: the files of a run (frames.jsonl, maps/*.tum, marker_map.json, events.jsonl,
# summary.json, effective_config.json), one writer per kind, shared by every mode.
add_library(monotag_output
  src/frame_log.cc
  src/run_output.cc
  src/run_summary.cc
)
add_library(monotag::output ALIAS monotag_output)
target_include_directories(monotag_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_output
  PUBLIC monotag::core monotag::frontend monotag::tracker nlohmann_json::nlohmann_json
  PRIVATE monotag_warnings)
