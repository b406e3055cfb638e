# core: geometry, camera models, ids, time, errors, logging, file and trajectory I/O.
add_library(monotag_core
  src/alignment.cc
  src/atlas_file.cc
  src/camera.cc
  src/errors.cc
  src/file_io.cc
  src/json_geometry.cc
  src/json_overrides.cc
  src/logging.cc
  src/map.cc
  src/map_parts.cc
  src/rigid3.cc
  src/sim3.cc
  src/staged_directory.cc
  src/time.cc
  src/trajectory.cc
  ${CMAKE_CURRENT_BINARY_DIR}/version.cc
)
# The version and git revision, refreshed at every build (see cmake/write_version.cmake).
add_custom_target(monotag_version_file
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/version.cc
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/write_version.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version.cc
  COMMENT "Version and git revision")
add_library(monotag::core ALIAS monotag_core)
add_dependencies(monotag_core monotag_version_file)
target_include_directories(monotag_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE spdlog::spdlog monotag_warnings)
