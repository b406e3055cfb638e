#include "monotag/tracker/publication.h"

#include <algorithm>
#include <cmath>

#include "monotag/backend/marker_bundle_adjustment.h"
#include "monotag/core/map.h"
#include "monotag/tracker/monocular_tracker.h"

namespace monotag {

AnchorConsistency CheckAnchorConsistency(const Camera& camera, const Rigid3d& world_from_camera,
                                         const std::vector<AnchorSighting>& sightings, const AnchorPoses& anchors) {
  AnchorConsistency result;
  const Rigid3d camera_from_world = world_from_camera.Inverse();
  bool conflict = false;
  for (const AnchorSighting& s : sightings) {
    const auto it = anchors.find(s.id);
    if (it == anchors.end()) continue;
    const auto& [world_from_marker, side_m] = it->second;
    const Rigid3d camera_from_marker = camera_from_world * world_from_marker;
    const double rms = MarkerObservationRms(camera, camera_from_world, world_from_marker, side_m, s.corners_px);
    result.marker_ids.push_back(s.id);
    if (!std::isfinite(rms) || camera_from_marker.translation.z() <= 0 || rms > 100.0) {
      conflict = true;
      continue;
    }
    result.max_rms_px = std::max(result.max_rms_px, rms);
  }
  result.status = result.marker_ids.empty()  ? "unobserved"
                  : conflict                 ? "conflict"
                  : result.max_rms_px > 2.5 ? "residual-warning"
                                             : "consistent";
  return result;
}

namespace {

AnchorPoses RegisteredAnchors(const Map& map) {
  AnchorPoses anchors;
  for (const auto& [id, marker] : map.markers())
    if (marker.registered) anchors[id] = {marker.world_from_marker, marker.side_m};
  return anchors;
}

CameraRecord PublishTrackedFrame(const MonocularTracker& tracker, const TrackedFrame& t, bool publish_arbitrary,
                                 const std::vector<AnchorPoses>& anchors_of_map) {
  const Atlas& atlas = tracker.atlas();
  CameraRecord c;
  c.frame = t.frame;
  c.reason = t.reason;
  const auto camera_from_world = tracker.CameraFromWorld(t);
  const bool metric = t.map >= 0 && atlas.maps()[t.map]->metric();
  if (t.map >= 0) {
    c.map_id = MapName(t.map);
    c.map_revision = atlas.maps()[t.map]->revision();
    c.metric_state = metric ? "metric" : "arbitrary-scale";
  }
  const bool contradicted = metric && atlas.maps()[t.map]->FrameScaleContradicted(FrameId(t.frame));
  if (contradicted) c.metric_state = "arbitrary-scale";
  if (!camera_from_world) return c;
  if (contradicted) {
    c.reason = "scale_contradicted";  // an interval closure found this stretch's scale wrong
  } else if (!metric && !publish_arbitrary) {
    c.reason = "map_not_metric";  // its scale is unknown: not published (output.arbitrary_scale)
  } else {
    c.valid = true;
    c.world_from_camera = camera_from_world->Inverse();
    c.source = t.source;
    c.metric_recovered_later = metric && !t.metric_at_capture;
    c.recovered = t.recovered;
    c.inliers = t.inliers;
    c.rms_px = t.rms_px;
    c.confidence = t.confidence;
    if (metric)
      c.anchor_consistency =
          CheckAnchorConsistency(tracker.camera(), c.world_from_camera, t.anchors_in_view, anchors_of_map[t.map]);
  }
  return c;
}

PublishedMap PublishTrackedMap(const Map& map, int index, bool publish_arbitrary) {
  PublishedMap out;
  out.map_id = MapName(index);
  out.metric = map.metric();
  // Maps never aligned to metric are exported on their own, never in one frame with others.
  out.published = map.metric() || publish_arbitrary;
  out.keyframes = static_cast<int>(map.keyframes().size());
  out.map_points = static_cast<int>(map.map_points().size());
  for (const auto& [id, marker] : map.markers()) {
    PublishedMarker m;
    m.id = id;
    m.side_m = marker.side_m;
    m.registered = marker.registered;
    m.side_contradicted = marker.side_contradicted;
    m.measured_side_m = marker.measured_side_m;
    m.world_from_marker = marker.world_from_marker;
    for (const auto& [k, kf] : map.keyframes())
      for (const KeyFrameMarker& o : kf.markers) m.observations += o.id == id;
    out.markers.push_back(m);
  }
  return out;
}

}  // namespace

Publication PublishTrackedRun(const MonocularTracker& tracker, bool publish_arbitrary_scale) {
  const Atlas& atlas = tracker.atlas();
  // A run without markers (mode orb) has no metric claim to protect: it publishes every map.
  const bool publish_arbitrary = publish_arbitrary_scale || !tracker.options().metric.enabled;
  std::vector<AnchorPoses> anchors_of_map;
  for (const auto& map : atlas.maps()) anchors_of_map.push_back(RegisteredAnchors(*map));
  Publication publication;
  for (const TrackedFrame& t : tracker.frames())
    publication.cameras.push_back(PublishTrackedFrame(tracker, t, publish_arbitrary, anchors_of_map));
  for (size_t m = 0; m < atlas.maps().size(); ++m) {
    if (atlas.maps()[m]->empty()) continue;  // merged into another map (map_merge event)
    publication.maps.push_back(PublishTrackedMap(*atlas.maps()[m], static_cast<int>(m), publish_arbitrary));
  }
  publication.events = tracker.events();
  return publication;
}

}  // namespace monotag
