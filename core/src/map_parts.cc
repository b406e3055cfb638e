// A map rebuilt from saved parts, and the checks that make untrusted parts safe to use:
// every id a part names exists, observations are mutual, the spanning tree has no cycle.

#include <cmath>
#include <memory>
#include <set>

#include "monotag/core/map.h"

namespace monotag {
namespace {

std::string KeyFrameName(KeyFrameId id) { return "keyframe " + std::to_string(id.value()); }
std::string PointName(MapPointId id) { return "point " + std::to_string(id.value()); }

bool FinitePose(const Rigid3d& pose) {
  return pose.rotation.coeffs().allFinite() && std::abs(pose.rotation.norm() - 1.0) < 1e-6 &&
         pose.translation.allFinite();
}

std::optional<std::string> KeyFrameInconsistency(const MapParts& parts, const KeyFrame& kf) {
  const std::string name = KeyFrameName(kf.id);
  if (!FinitePose(kf.camera_from_world)) return name + " has a pose that is not a finite rigid motion";
  if (kf.point_of_keypoint.size() != kf.keypoints.size())
    return name + " has " + std::to_string(kf.keypoints.size()) + " keypoints but " +
           std::to_string(kf.point_of_keypoint.size()) + " point links";
  for (size_t i = 0; i < kf.point_of_keypoint.size(); ++i) {
    const MapPointId p = kf.point_of_keypoint[i];
    if (!p.valid()) continue;
    const auto point = parts.points.find(p);
    if (point == parts.points.end()) return name + " observes " + PointName(p) + ", which does not exist";
    const auto back = point->second.observations.find(kf.id);
    if (back == point->second.observations.end() || back->second != static_cast<int>(i))
      return name + " observes " + PointName(p) + " at keypoint " + std::to_string(i) + ", which the point does not record";
  }
  if (kf.parent.valid() && (kf.parent == kf.id || !parts.keyframes.count(kf.parent)))
    return name + " has parent " + std::to_string(kf.parent.value()) + ", which is not another keyframe of the map";
  if (kf.parent.valid() && !parts.keyframes.at(kf.parent).children.count(kf.id))
    return name + " is not among its parent's children";
  for (const KeyFrameId c : kf.children) {
    const auto child = parts.keyframes.find(c);
    if (child == parts.keyframes.end() || child->second.parent != kf.id)
      return name + " lists child " + std::to_string(c.value()) + ", whose parent it is not";
  }
  for (const auto& [k, weight] : kf.covisibility)
    if (k == kf.id || !parts.keyframes.count(k) || weight < 0)
      return name + " is covisible with " + KeyFrameName(k) + ", which is not another keyframe of the map";
  for (const KeyFrameId k : kf.loop_edges)
    if (k == kf.id || !parts.keyframes.count(k))
      return name + " has a loop edge to " + KeyFrameName(k) + ", which is not another keyframe of the map";
  for (const KeyFrameMarker& m : kf.markers) {
    if (!(m.side_m > 0.0) || !std::isfinite(m.side_m) || !(m.weight > 0.0 && m.weight <= 1.0) || !std::isfinite(m.rms_px))
      return name + " holds marker " + std::to_string(m.id) + " evidence with a side, weight or RMS out of range";
    for (const Eigen::Vector2d& c : m.corners_px)
      if (!c.allFinite()) return name + " holds marker " + std::to_string(m.id) + " corners that are not finite";
    for (const Rigid3d& pose : m.camera_from_marker)
      if (!FinitePose(pose)) return name + " holds a marker pose that is not a finite rigid motion";
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> MapPartsInconsistency(const MapParts& parts) {
  for (const auto& [id, kf] : parts.keyframes) {
    if (id != kf.id || !id.valid()) return KeyFrameName(kf.id) + " is stored under id " + std::to_string(id.value());
    if (auto why = KeyFrameInconsistency(parts, kf)) return why;
  }
  // Walks up the tree end within as many steps as there are keyframes, or there is a cycle.
  for (const auto& [id, kf] : parts.keyframes) {
    KeyFrameId at = kf.parent;
    for (size_t steps = 0; at.valid(); ++steps) {
      if (steps > parts.keyframes.size()) return "the spanning tree has a cycle through " + KeyFrameName(id);
      at = parts.keyframes.at(at).parent;
    }
  }
  for (const auto& [id, point] : parts.points) {
    const std::string name = PointName(point.id);
    if (id != point.id || !id.valid()) return name + " is stored under id " + std::to_string(id.value());
    if (!point.position_world.allFinite()) return name + " has a position that is not finite";
    if (point.times_visible < 0 || point.times_found < 0) return name + " has negative visibility counts";
    for (const auto& [k, index] : point.observations) {
      const auto kf = parts.keyframes.find(k);
      if (kf == parts.keyframes.end()) return name + " is observed by " + KeyFrameName(k) + ", which does not exist";
      if (index < 0 || index >= static_cast<int>(kf->second.point_of_keypoint.size()) ||
          kf->second.point_of_keypoint[index] != point.id)
        return name + " is observed by " + KeyFrameName(k) + " at keypoint " + std::to_string(index) +
               ", which the keyframe does not record";
    }
  }
  for (const auto& [id, marker] : parts.markers) {
    if (id != marker.id) return "marker " + std::to_string(marker.id) + " is stored under id " + std::to_string(id);
    if (!(marker.side_m > 0.0) || !std::isfinite(marker.side_m) || !FinitePose(marker.world_from_marker) ||
        !std::isfinite(marker.measured_side_m))
      return "marker " + std::to_string(id) + " has a side or pose out of range";
  }
  if (parts.scale_contradicted_from.valid() && !parts.keyframes.count(parts.scale_contradicted_from))
    return "the scale contradiction starts at " + KeyFrameName(parts.scale_contradicted_from) + ", which does not exist";
  if (parts.revision < 0) return "the revision is negative";
  return std::nullopt;
}

std::unique_ptr<Map> Map::FromParts(MapParts parts) {
  if (auto why = MapPartsInconsistency(parts)) ThrowInvariant(__FILE__, __LINE__, *why);
  auto map = std::make_unique<Map>(parts.id);
  map->revision_ = parts.revision;
  map->metric_ = parts.metric;
  map->scale_contradicted_from_ = parts.scale_contradicted_from;
  map->next_keyframe_ = parts.keyframes.empty() ? 0 : parts.keyframes.rbegin()->first.value() + 1;
  map->next_point_ = parts.points.empty() ? 0 : parts.points.rbegin()->first.value() + 1;
  map->keyframes_ = std::move(parts.keyframes);
  map->points_ = std::move(parts.points);
  map->markers_ = std::move(parts.markers);
  return map;
}

}  // namespace monotag
