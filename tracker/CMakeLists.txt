# tracker: the only writer of map structure: marker-only reconstruction, the visual and
# metric SLAM tracker, local mapping, loops, interval closures and the Atlas.
add_library(monotag_tracker
  src/marker_reconstruction.cc
  src/marker_tracking.cc
  src/anchor_views.cc
  src/frame_tracker.cc
  src/interval_closure.cc
  src/local_mapping.cc
  src/point_fusion.cc
  src/loop_closing.cc
  src/loop_consistency.cc
  src/map_correction.cc
  src/map_merging.cc
  src/monocular_tracker.cc
  src/place_recognition.cc
  src/pose_support.cc
  src/rigid_group_pose.cc
  src/two_view_initializer.cc
)
add_library(monotag::tracker ALIAS monotag_tracker)
target_include_directories(monotag_tracker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_tracker
  PUBLIC monotag::core monotag::frontend monotag::backend
  PRIVATE opencv_core opencv_calib3d monotag_warnings)
