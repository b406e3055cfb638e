# backend: Ceres cost functors and solvers. Changes values, returns residuals; never
# edits map structure. Autodiff templates stay in few translation units.

add_library(monotag_backend
  src/cost_factories.cc
  src/joint_bundle_adjustment.cc
  src/marker_bundle_adjustment.cc
  src/point_bundle_adjustment.cc
  src/pose_graph.cc
  src/silent_solve.cc
  src/solver_logging.cc
)
add_library(monotag::backend ALIAS monotag_backend)
target_include_directories(monotag_backend PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_backend
  PUBLIC monotag::core
  PRIVATE Ceres::ceres monotag_warnings)
