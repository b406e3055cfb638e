# core: geometry, camera models, ids, time, errors, logging, file and trajectory I/O.
add_library(monotag_core
  src/alignment.cc
  src/camera.cc
  src/errors.cc
  src/file_io.cc
  src/json_geometry.cc
  src/json_overrides.cc
  src/logging.cc
  src/map.cc
  src/rigid3.cc
  src/sim3.cc
  src/time.cc
  src/trajectory.cc
)
add_library(monotag::core ALIAS monotag_core)
target_include_directories(monotag_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE spdlog::spdlog monotag_warnings)
