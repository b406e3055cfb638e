#include "slam/map_correction.h"

#include <algorithm>

namespace monotag {

std::map<KeyFrameId, int> KeyFrameNodes(const Map& map) {
  std::map<KeyFrameId, int> nodes;
  for (const auto& [id, kf] : map.keyframes()) nodes.emplace(id, static_cast<int>(nodes.size()));
  return nodes;
}

void AddEssentialEdges(const Map& map, const std::map<KeyFrameId, int>& nodes,
                       const std::map<KeyFrameId, Sim3d>& poses, int min_weight,
                       std::set<std::pair<KeyFrameId, KeyFrameId>>* inserted, std::vector<PoseGraphEdge>* edges) {
  auto add = [&](KeyFrameId i, KeyFrameId j) {
    const auto key = std::minmax(i, j);
    if (!inserted->insert({key.first, key.second}).second) return;
    edges->push_back({nodes.at(i), nodes.at(j), poses.at(i) * poses.at(j).Inverse(), 1.0});
  };
  for (const auto& [id, kf] : map.keyframes()) {
    if (kf.parent.valid() && map.HasKeyFrame(kf.parent)) add(id, kf.parent);
    for (const KeyFrameId l : kf.loop_edges)
      if (map.HasKeyFrame(l)) add(id, l);
    for (const auto& [other, weight] : kf.covisibility)
      if (weight >= min_weight && map.HasKeyFrame(other)) add(id, other);
  }
}

void ApplyKeyFrameSimilarities(Map* map, const std::map<KeyFrameId, Sim3d>& before,
                               const std::map<KeyFrameId, Sim3d>& after) {
  for (const auto& [id, point] : map->map_points()) {
    KeyFrameId reference = point.reference;
    if (!map->HasKeyFrame(reference)) {
      if (point.observations.empty()) continue;
      reference = point.observations.begin()->first;
    }
    map->mutable_map_point(id).position_world =
        after.at(reference).Inverse() * (before.at(reference) * point.position_world);
  }
  for (const auto& [marker_id, marker] : map->markers()) {
    for (const auto& [id, kf] : map->keyframes()) {
      const bool seen = std::any_of(kf.markers.begin(), kf.markers.end(),
                                    [&](const KeyFrameMarker& m) { return m.id == marker_id; });
      if (!seen) continue;
      map->mutable_marker(marker_id).world_from_marker =
          (after.at(id).Inverse() * before.at(id)).TransformPose(marker.world_from_marker);
      break;
    }
  }
  for (const auto& [id, kf] : map->keyframes()) {
    const Sim3d& s = after.at(id);
    map->mutable_keyframe(id).camera_from_world = Rigid3d(s.rotation, s.translation / s.scale());
    map->ScaleFrameAnchors(id, 1.0 / s.scale());
  }
  map->BumpRevision();
}

}  // namespace monotag
