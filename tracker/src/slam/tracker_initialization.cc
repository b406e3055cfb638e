// Starting a map: marker-seeded (a strong anchor observation) or from two views, and the
// first ORB structure of a marker-seeded map.

#include "monotag/tracker/monocular_tracker.h"

#include <cmath>
#include <limits>

#include "monotag/core/angles.h"
#include "monotag/frontend/orb_matcher.h"
#include "slam/tracker_parts.h"

namespace monotag {

bool MonocularTracker::TryMarkerStart(const PreparedFrame& current, TrackedFrame* record) {
  // Back into a metric map whose registered anchors are in view, the latest map first.
  for (int m = static_cast<int>(atlas_.maps().size()) - 1; m >= 0; --m) {
    Map& map = *atlas_.maps()[m];
    if (!map.metric()) continue;
    const MarkerPose pose = PoseFromMarkers(camera_, map, current.markers, std::nullopt, options_.metric);
    if (!pose.ok) continue;
    // Link the new keyframe to the ORB points around its nearest keyframe, if they match.
    KeyFrameId nearest;
    double nearest_distance = std::numeric_limits<double>::infinity();
    const Eigen::Vector3d centre = pose.camera_from_world.Inverse().translation;
    for (const auto& [id, kf] : map.keyframes()) {
      const double d = (kf.camera_from_world.Inverse().translation - centre).norm();
      if (d < nearest_distance) nearest_distance = d, nearest = id;
    }
    FrameTrackingResult tracked = TrackFrame(camera_, map, LocalPointsAround(map, nearest), current.features,
                                             pose.camera_from_world, options_.tracking);
    if (!tracked.ok) tracked.inlier_matches.clear();
    tracked.camera_from_world = pose.camera_from_world;
    tracked.inliers = 4 * static_cast<int>(pose.marker_ids.size());
    const KeyFrameId keyframe = MakeKeyFrame(&map, current, pose.camera_from_world);
    map.mutable_keyframe(keyframe).markers = current.markers;
    for (const auto& [index, point] : tracked.inlier_matches) map.AddObservation(keyframe, index, point);
    map.UpdateConnections(keyframe);
    Emit(EventType::kRelocalization, current, m,
         "markers " + std::to_string(pose.marker_ids.size()) + " registered anchor(s), rms " +
         std::to_string(pose.rms_px) + " px, " + std::to_string(tracked.inlier_matches.size()) +
         " ORB matches");
    record->map = m;
    record->reason = "ok";
    record->source = "marker";
    record->inliers = tracked.inliers;
    record->marker_ids = pose.marker_ids;
    record->marker_rms_px = pose.rms_px;
    SetSupport(map, current, {}, pose.camera_from_world, record);
    StartTracking(m, keyframe, tracked.inliers, pose.camera_from_world);
    return true;
  }
  // A strong anchor observation seeds a metric map: the anchor is the world, the camera
  // pose its single-view pose; ORB points join by triangulation once the camera moves.
  const KeyFrameMarker* seed = StrongestSeed(current.markers, options_.metric);
  if (!seed) return false;
  Map& map = atlas_.CreateMap();
  const int map_index = static_cast<int>(atlas_.maps().size()) - 1;
  if (map_index > 0) Emit(EventType::kNewMap, current, map_index, "marker-seeded");
  MarkerLandmark& anchor = map.mutable_marker(seed->id);
  anchor.id = seed->id;
  anchor.side_m = seed->side_m;
  anchor.registered = true;
  map.SetMetric();
  const Rigid3d camera_from_world = seed->camera_from_marker[0];
  const KeyFrameId keyframe = MakeKeyFrame(&map, current, camera_from_world);
  map.mutable_keyframe(keyframe).markers = current.markers;
  Emit(EventType::kInitialization, current, map_index,
       "marker-seeded from marker " + std::to_string(seed->id) + ", rms " + std::to_string(seed->rms_px) +
       " px, distance " + std::to_string(camera_from_world.translation.norm()) + " m");
  record->map = map_index;
  record->reason = "ok";
  record->source = "marker";
  record->inliers = 4;
  record->marker_ids = {seed->id};
  record->marker_rms_px = seed->rms_px;
  SetSupport(map, current, {}, camera_from_world, record);
  StartTracking(map_index, keyframe, 4, camera_from_world);
  return true;
}

void MonocularTracker::TryInitialize(const PreparedFrame& current, TrackedFrame* record) {
  record->reason = "not_initialized";
  if (!current.markers.empty() && TryMarkerStart(current, record)) return;
  // A map the camera has been in before is better than a new one.
  if (ResumeInAnotherMap(current, record)) return;
  if (!init_reference_ || current.frame - init_reference_->frame > options_.max_initialization_gap) {
    if (static_cast<int>(current.features.keypoints.size()) >= options_.min_initialization_matches)
      init_reference_ = current;
    else
      init_reference_.reset();
    record->reason = "too_few_features";
    return;
  }
  const auto matches = MatchBruteForce(init_reference_->features.descriptors, current.features.descriptors);
  if (static_cast<int>(matches.size()) < options_.min_initialization_matches) {
    init_reference_ = current;  // the view changed too much: start over from here
    record->reason = "too_few_matches";
    return;
  }
  std::vector<Eigen::Vector2d> first, second;
  for (const auto& m : matches) {
    first.push_back(init_reference_->features.keypoints[m.first].pixel);
    second.push_back(current.features.keypoints[m.second].pixel);
  }
  const TwoViewResult two_view = InitializeTwoView(camera_, first, second, options_.initialization);
  if (!two_view.success) {
    record->reason = "initialization_" + two_view.reason;  // under-constrained: no pose
    return;
  }
  Map& map = atlas_.CreateMap();
  const int map_index = static_cast<int>(atlas_.maps().size()) - 1;
  if (map_index > 0) Emit(EventType::kNewMap, current, map_index, "after a loss");
  const KeyFrameId k0 = MakeKeyFrame(&map, *init_reference_, Rigid3d());
  const KeyFrameId k1 = MakeKeyFrame(&map, current, two_view.second_from_first);
  for (size_t i = 0; i < matches.size(); ++i) {
    if (!two_view.triangulated[i]) continue;
    const MapPointId p = map.AddMapPoint(two_view.points[i], init_reference_->features.descriptors[matches[i].first], k0);
    map.AddObservation(k0, matches[i].first, p);
    map.AddObservation(k1, matches[i].second, p);
  }
  map.UpdateConnections(k0);
  map.UpdateConnections(k1);
  LocalBundleAdjustment(camera_, &map, k1, options_.local_bundle);
  Emit(EventType::kInitialization, current, map_index,
       two_view.model + ", " + std::to_string(two_view.num_points) + " points, parallax " +
       std::to_string(two_view.parallax_deg) + " deg, from frame " +
       std::to_string(init_reference_->frame));
  // The reference frame's pose is a measurement too (its keyframe): publish it.
  const auto keyframe_matches = [&](KeyFrameId k) {
    std::vector<std::pair<int, MapPointId>> observed;
    const std::vector<MapPointId>& points = map.keyframe(k).point_of_keypoint;
    for (size_t i = 0; i < points.size(); ++i)
      if (points[i].valid()) observed.push_back({static_cast<int>(i), points[i]});
    return observed;
  };
  for (TrackedFrame& earlier : frames_) {
    if (earlier.frame != init_reference_->frame) continue;
    earlier.map = map_index;
    earlier.reason = "ok";
    earlier.source = "orb";
    earlier.inliers = two_view.num_points;
    SetSupport(map, *init_reference_, keyframe_matches(k0), map.keyframe(k0).camera_from_world, &earlier);
  }
  record->map = map_index;
  record->reason = "ok";
  record->source = "orb";
  record->inliers = two_view.num_points;
  SetSupport(map, current, keyframe_matches(k1), map.keyframe(k1).camera_from_world, record);
  map.mutable_keyframe(k0).markers = init_reference_->markers;
  map.mutable_keyframe(k1).markers = current.markers;
  StartTracking(map_index, k1, two_view.num_points, map.keyframe(k1).camera_from_world);
  velocity_ = last_pose_ * map.keyframe(k0).camera_from_world.Inverse();
}

bool MonocularTracker::SeedStructure(Map* map, const PreparedFrame& current, const Rigid3d& camera_from_world) {
  const KeyFrameId reference = reference_keyframe_;
  const Rigid3d reference_from_world = map->keyframe(reference).camera_from_world;
  const std::vector<OrbDescriptor> descriptors = KeyPointDescriptors(map->keyframe(reference));
  const auto matches = MatchBruteForce(descriptors, current.features.descriptors);
  if (static_cast<int>(matches.size()) < options_.min_initialization_matches) return false;
  std::vector<Eigen::Vector2d> first, second;
  for (const auto& m : matches) {
    first.push_back(map->keyframe(reference).keypoints[m.first].pixel);
    second.push_back(current.features.keypoints[m.second].pixel);
  }
  const TwoViewResult two_view = InitializeTwoView(camera_, first, second, options_.initialization);
  if (!two_view.success) return false;
  // The images and the markers must tell the same relative motion: a planar scene can give a
  // wrong homography decomposition that no later optimisation undoes.
  const Rigid3d marker_motion = camera_from_world * reference_from_world.Inverse();
  const double rotation_deg = marker_motion.rotation.angularDistance(two_view.second_from_first.rotation) * kRadToDeg;
  const double direction_deg =
      std::acos(std::clamp(marker_motion.translation.normalized().dot(two_view.second_from_first.translation.normalized()),
                           -1.0, 1.0)) *
      kRadToDeg;
  if (rotation_deg > options_.metric.seed_max_rotation_disagreement_deg ||
      direction_deg > options_.metric.seed_max_direction_disagreement_deg) {
    Emit(EventType::kStructureRejected, current, current_map_,
         two_view.model + " disagrees with the markers: rotation " + std::to_string(rotation_deg) +
         " deg, translation direction " + std::to_string(direction_deg) + " deg");
    return false;
  }
  const double baseline =
      (camera_from_world.Inverse().translation - reference_from_world.Inverse().translation).norm();
  const double scale = baseline / two_view.second_from_first.translation.norm();
  Rigid3d second_from_first = two_view.second_from_first;
  second_from_first.translation *= scale;
  const KeyFrameId keyframe = MakeKeyFrame(map, current, second_from_first * reference_from_world);
  map->mutable_keyframe(keyframe).markers = current.markers;
  const Rigid3d world_from_reference = reference_from_world.Inverse();
  int created = 0;
  for (size_t i = 0; i < matches.size(); ++i) {
    if (!two_view.triangulated[i] || map->keyframe(reference).point_of_keypoint[matches[i].first].valid()) continue;
    const MapPointId p =
        map->AddMapPoint(world_from_reference * (scale * two_view.points[i]), descriptors[matches[i].first], reference);
    map->AddObservation(reference, matches[i].first, p);
    map->AddObservation(keyframe, matches[i].second, p);
    ++created;
  }
  map->UpdateConnections(reference);
  map->UpdateConnections(keyframe);
  LocalBundleAdjustment(camera_, map, keyframe, options_.local_bundle);
  Emit(EventType::kKeyFrame, current, current_map_,
       "two-view structure (" + two_view.model + ", parallax " + std::to_string(two_view.parallax_deg) +
       " deg): " + std::to_string(created) + " points at the marker baseline " +
       std::to_string(baseline) + " m");
  UpdateMetricState(map, current);
  last_pose_ = map->keyframe(keyframe).camera_from_world;
  reference_keyframe_ = keyframe;
  reference_tracked_ = created;
  frames_since_keyframe_ = 0;
  return true;
}

}  // namespace monotag
