// Publication of the marker-only reconstruction (publication.h).

#include <algorithm>

#include "monotag/tracker/marker_reconstruction.h"
#include "monotag/tracker/publication.h"

namespace monotag {
namespace {

CameraRecord PublishMarkerFrame(const Camera& camera, const FrameMarkers& frame, const FramePoseResult& pose,
                                const MarkerReconstruction& reconstruction, double max_frame_rms_px) {
  CameraRecord c;
  c.frame = frame.frame;
  c.reason = pose.reason;
  c.map_revision = reconstruction.map_revision;
  if (!pose.valid) return c;
  const ReconstructedMap& map = reconstruction.maps[pose.map];
  c.valid = true;
  c.world_from_camera = pose.world_from_camera;
  c.source = "marker";
  c.metric_state = "metric";
  c.map_id = map.map_id;
  c.inliers = 4 * static_cast<int>(pose.marker_ids.size());
  c.rms_px = pose.rms_px;
  int usable = 0;
  std::vector<AnchorSighting> sightings;
  for (const AdmittedMarker& m : frame.markers) {
    if (!m.accepted) continue;
    usable += map.world_from_marker.count(m.detection.id) > 0;
    sightings.push_back({m.detection.id, m.detection.corners_px});
  }
  // Share of the map's admitted markers that support the pose, discounted by its residual.
  c.confidence = static_cast<double>(pose.marker_ids.size()) / std::max(1, usable) *
                 std::max(0.0, 1.0 - pose.rms_px / max_frame_rms_px);
  AnchorPoses anchors;
  for (const auto& [id, world_from_marker] : map.world_from_marker) anchors[id] = {world_from_marker, map.side_m.at(id)};
  c.anchor_consistency = CheckAnchorConsistency(camera, c.world_from_camera, sightings, anchors);
  return c;
}

PublishedMap PublishMarkerMap(const ReconstructedMap& map) {
  PublishedMap out;
  out.map_id = map.map_id;
  out.metric = true;  // known marker sides: every marker-only map is metric
  out.published = true;
  out.root_marker = map.root_marker;
  out.observations_of = "frames";
  for (const auto& [id, world_from_marker] : map.world_from_marker) {
    PublishedMarker m;
    m.id = id;
    m.side_m = map.side_m.at(id);
    m.registered = true;
    m.world_from_marker = world_from_marker;
    const auto it = map.observations.find(id);
    m.observations = it == map.observations.end() ? 0 : it->second;
    out.markers.push_back(m);
  }
  return out;
}

}  // namespace

Publication PublishMarkerRun(const Camera& camera, const std::vector<FrameMarkers>& frames,
                             const MarkerReconstruction& reconstruction, double max_frame_rms_px) {
  Publication publication;
  for (size_t i = 0; i < frames.size(); ++i)
    publication.cameras.push_back(
        PublishMarkerFrame(camera, frames[i], reconstruction.frames[i], reconstruction, max_frame_rms_px));
  for (const ReconstructedMap& map : reconstruction.maps) publication.maps.push_back(PublishMarkerMap(map));
  // A left-out marker is listed in the map of the markers that contradict it.
  for (const SideContradiction& c : reconstruction.side_contradictions) {
    for (size_t i = 0; i < reconstruction.maps.size(); ++i) {
      if (!reconstruction.maps[i].world_from_marker.count(c.against.front())) continue;
      PublishedMarker m;
      m.id = c.id;
      m.side_m = c.declared_side_m;
      m.side_contradicted = true;
      m.measured_side_m = c.measured_side_m;
      publication.maps[i].markers.push_back(m);
      break;
    }
  }
  publication.events = reconstruction.events;
  return publication;
}

}  // namespace monotag
