#include "slam/map_merging.h"

#include <algorithm>

#include "monotag/backend/marker_bundle_adjustment.h"

namespace monotag {

bool CurrentMapSurvives(const Map& current, int current_index, const Map& other, int other_index) {
  if (current.metric() != other.metric()) return current.metric();
  return current_index < other_index;
}

Sim3d CurrentWorldFromOtherWorld(const Map& current, KeyFrameId keyframe, const Map& other, const LoopResult& place) {
  return Sim3d(current.keyframe(keyframe).camera_from_world).Inverse() * place.current_from_loop *
         Sim3d(other.keyframe(place.loop_keyframe).camera_from_world);
}

double CommonAnchorDisagreement(const Map& current, const Map& other, const Sim3d& current_from_other) {
  double worst = -1.0;
  for (const auto& [id, marker] : other.markers()) {
    const auto it = current.markers().find(id);
    if (!marker.registered || it == current.markers().end() || !it->second.registered) continue;
    const Eigen::Vector3d moved = current_from_other * marker.world_from_marker.translation;
    worst = std::max(worst, (moved - it->second.world_from_marker.translation).norm());
  }
  return worst;
}

MapMergeResult MergeMaps(Map* current, KeyFrameId keyframe, Map* other, const LoopResult& place,
                         bool current_survives) {
  MapMergeResult result;
  result.current_survives = current_survives;
  // current_world_from_other_world, through the two matched cameras.
  const Sim3d current_from_other = CurrentWorldFromOtherWorld(*current, keyframe, *other, place);
  Map* survivor = current_survives ? current : other;
  Map* absorbed = current_survives ? other : current;
  const Sim3d survivor_from_absorbed = current_survives ? current_from_other : current_from_other.Inverse();
  result.scale = survivor_from_absorbed.scale();
  absorbed->ApplySimilarity(survivor_from_absorbed);
  const KeyFrameId attach_to = current_survives ? keyframe : place.loop_keyframe;
  result.ids = survivor->Absorb(absorbed, attach_to);
  auto in_survivor = [&](MapPointId p, bool on_current_side) {
    return on_current_side == current_survives ? p : result.ids.points.at(p);
  };
  const KeyFrameId current_keyframe = current_survives ? keyframe : result.ids.keyframes.at(keyframe);
  const KeyFrameId loop_keyframe = current_survives ? result.ids.keyframes.at(place.loop_keyframe) : place.loop_keyframe;
  result.current_keyframe = current_keyframe;
  // The survivor's points stay; their duplicates from the absorbed map are fused into them.
  for (const auto& [current_point, loop_point] : place.fused) {
    const MapPointId a = in_survivor(current_point, true), b = in_survivor(loop_point, false);
    const MapPointId keep = current_survives ? a : b, drop = current_survives ? b : a;
    if (survivor->HasMapPoint(keep) && survivor->HasMapPoint(drop) && keep != drop) {
      survivor->ReplaceMapPoint(drop, keep);
      ++result.fused;
    }
  }
  for (const auto& [index, loop_point] : place.projected) {
    const MapPointId point = in_survivor(loop_point, false);
    if (!survivor->HasMapPoint(point) || survivor->map_point(point).observations.count(current_keyframe)) continue;
    const MapPointId existing = survivor->keyframe(current_keyframe).point_of_keypoint[index];
    if (!existing.valid()) {
      survivor->AddObservation(current_keyframe, index, point);
      ++result.fused;
    }
  }
  survivor->mutable_keyframe(current_keyframe).loop_edges.insert(loop_keyframe);
  survivor->mutable_keyframe(loop_keyframe).loop_edges.insert(current_keyframe);
  for (const KeyFrameId k : {current_keyframe, loop_keyframe}) {
    survivor->UpdateConnections(k);
    for (const KeyFrameId n : survivor->CovisibleKeyFrames(k)) survivor->UpdateConnections(n);
  }
  survivor->BumpRevision();
  return result;
}

int CommonAnchorForMerge(const Camera& camera, const Map& current, const Map& other,
                         const AnchorMergeOptions& options) {
  for (const auto& [id, marker] : current.markers()) {
    const auto it = other.markers().find(id);
    if (!marker.registered || it == other.markers().end() || !it->second.registered) continue;
    int keyframes = 0;
    TimestampNs first = 0, last = 0;
    for (const auto& [k, kf] : current.keyframes())
      for (const KeyFrameMarker& o : kf.markers) {
        if (o.id != id || o.weight < 1.0) continue;
        const double rms =
            MarkerObservationRms(camera, kf.camera_from_world, marker.world_from_marker, marker.side_m, o.corners_px);
        if (!(rms <= options.max_rms_px)) continue;
        // Earliest and latest, not first and last by id: a loaded Atlas's keyframes come
        // from another recording's clock.
        first = keyframes == 0 ? kf.timestamp_ns : std::min(first, kf.timestamp_ns);
        last = keyframes == 0 ? kf.timestamp_ns : std::max(last, kf.timestamp_ns);
        ++keyframes;
      }
    if (keyframes >= options.min_keyframes && NsToSeconds(last - first) >= options.min_span_s) return id;
  }
  return -1;
}

Sim3d CurrentWorldFromOtherWorldThroughAnchor(const Map& current, const Map& other, int marker) {
  return Sim3d(current.markers().at(marker).world_from_marker * other.markers().at(marker).world_from_marker.Inverse());
}

MapMergeResult MergeMapsThroughAnchor(Map* current, KeyFrameId keyframe, Map* other, int marker,
                                      bool current_survives) {
  MapMergeResult result;
  result.current_survives = current_survives;
  const Sim3d current_from_other = CurrentWorldFromOtherWorldThroughAnchor(*current, *other, marker);
  Map* survivor = current_survives ? current : other;
  Map* absorbed = current_survives ? other : current;
  absorbed->ApplySimilarity(current_survives ? current_from_other : current_from_other.Inverse());
  KeyFrameId attach_to = survivor->keyframes().rbegin()->first;
  for (auto it = survivor->keyframes().rbegin(); it != survivor->keyframes().rend(); ++it)
    if (std::any_of(it->second.markers.begin(), it->second.markers.end(),
                    [&](const KeyFrameMarker& o) { return o.id == marker; })) {
      attach_to = it->first;
      break;
    }
  result.ids = survivor->Absorb(absorbed, attach_to);
  result.current_keyframe = current_survives ? keyframe : result.ids.keyframes.at(keyframe);
  survivor->BumpRevision();
  return result;
}

}  // namespace monotag
