# tracker: the only writer of map structure, in three groups of sources:
#   src/marker_only/  the batch marker-only reconstruction (mode markers)
#   src/slam/         the visual SLAM: tracking, initialisation, relocalisation, local
#                     mapping, loops, map merging, place recognition
#   src/metric/       the metric-anchor layer: marker poses, anchor registration,
#                     metricisation, interval closure and re-anchoring
# and, shared by both modes, the publication of a run and its event types (src/).
# Public headers: include/monotag/tracker/; the rest are private to src/.
add_library(monotag_tracker
  src/map_events.cc
  src/marker_side_fit.cc
  src/publication.cc
  src/marker_only/declared_side_check.cc
  src/marker_only/marker_publication.cc
  src/marker_only/marker_reconstruction.cc
  src/marker_only/rigid_group_pose.cc
  src/marker_only/wrist_poses.cc
  src/slam/frame_refinement.cc
  src/slam/frame_tracker.cc
  src/slam/local_mapping.cc
  src/slam/loop_closing.cc
  src/slam/map_recovery.cc
  src/slam/loop_consistency.cc
  src/slam/map_correction.cc
  src/slam/map_merging.cc
  src/slam/monocular_tracker.cc
  src/slam/place_recognition.cc
  src/slam/point_fusion.cc
  src/slam/pose_support.cc
  src/slam/tracker_initialization.cc
  src/slam/tracker_loops.cc
  src/slam/tracker_map_merges.cc
  src/slam/tracker_relocalization.cc
  src/slam/two_view_initializer.cc
  src/metric/anchor_ranges.cc
  src/metric/anchor_recovery.cc
  src/metric/anchor_views.cc
  src/metric/interval_closure.cc
  src/metric/marker_tracking.cc
  src/metric/tracker_anchors.cc
)
add_library(monotag::tracker ALIAS monotag_tracker)
target_include_directories(monotag_tracker
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(monotag_tracker
  PUBLIC monotag::core monotag::frontend monotag::backend
  PRIVATE opencv_core opencv_calib3d monotag_warnings)
