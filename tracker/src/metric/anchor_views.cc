#include "metric/anchor_views.h"

#include <algorithm>

namespace monotag {

std::optional<Sim3d> FitSimilarity(const std::vector<AnchorView>& views) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (const AnchorView& v : views) {
    Eigen::Quaterniond q = v.marker_from_camera * v.map_from_camera.conjugate();
    if (sum.dot(q.coeffs()) < 0) q.coeffs() *= -1.0;
    sum += q.coeffs();
  }
  const Eigen::Quaterniond rotation = Eigen::Quaterniond(sum).normalized();
  Eigen::Vector3d mean_map = Eigen::Vector3d::Zero(), mean_marker = Eigen::Vector3d::Zero();
  for (const AnchorView& v : views) {
    mean_map += v.centre_map / static_cast<double>(views.size());
    mean_marker += v.centre_marker / static_cast<double>(views.size());
  }
  double numerator = 0.0, denominator = 0.0;
  for (const AnchorView& v : views) {
    const Eigen::Vector3d rotated = rotation * (v.centre_map - mean_map);
    numerator += rotated.dot(v.centre_marker - mean_marker);
    denominator += rotated.squaredNorm();
  }
  if (!(denominator > 0) || !(numerator > 0)) return std::nullopt;
  const double scale = numerator / denominator;
  return Sim3d(scale, rotation, mean_marker - scale * (rotation * mean_map));
}

std::map<int, std::vector<AnchorView>> AnchorViews(const Map& map, int* observations,
                                                   int* keyframes) {
  std::map<int, std::vector<AnchorView>> views;
  for (const auto& [id, kf] : map.keyframes()) {
    bool any = false;
    for (const KeyFrameMarker& m : kf.markers) {
      if (m.weight < 1.0 || !m.resolved) continue;
      const Rigid3d map_from_camera = kf.camera_from_world.Inverse();
      const Rigid3d marker_from_camera = m.camera_from_marker[0].Inverse();
      views[m.id].push_back({map_from_camera.translation, marker_from_camera.translation,
                             map_from_camera.rotation, marker_from_camera.rotation, id, &m});
      if (observations) ++*observations;
      any = true;
    }
    if (keyframes) *keyframes += any;
  }
  return views;
}

double MarkerTravel(const std::vector<AnchorView>& views) {
  double travel = 0.0;
  for (const AnchorView& a : views)
    for (const AnchorView& b : views)
      travel = std::max(travel, (a.centre_marker - b.centre_marker).norm());
  return travel;
}

bool SeesRegisteredAnchor(const Map& map, const KeyFrame& keyframe) {
  return std::any_of(keyframe.markers.begin(), keyframe.markers.end(), [&](const KeyFrameMarker& m) {
    const auto it = map.markers().find(m.id);
    return m.weight >= 1.0 && it != map.markers().end() && it->second.registered;
  });
}

std::set<int> AnchorsAwaitingClosure(const Map& map) {
  std::set<int> seen, beside_registered;
  for (const auto& [id, kf] : map.keyframes()) {
    const bool with_registered = SeesRegisteredAnchor(map, kf);
    for (const KeyFrameMarker& m : kf.markers) {
      seen.insert(m.id);
      if (with_registered) beside_registered.insert(m.id);
    }
  }
  std::set<int> awaiting;
  for (const int id : seen) {
    const auto it = map.markers().find(id);
    const bool settled =
        it != map.markers().end() && (it->second.registered || it->second.closure_checked);
    if (!settled && !beside_registered.count(id)) awaiting.insert(id);
  }
  return awaiting;
}

}  // namespace monotag
