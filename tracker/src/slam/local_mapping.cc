#include "slam/local_mapping.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <set>

#include "monotag/backend/joint_bundle_adjustment.h"
#include "monotag/core/angles.h"
#include "monotag/frontend/orb_matcher.h"

namespace monotag {
namespace {


double Chi2(const Camera& camera, const Rigid3d& camera_from_world, const Eigen::Vector3d& point,
            const KeyPointObservation& k, double scale_factor) {
  const auto pixel = camera.Project(camera_from_world * point);
  if (!pixel) return 1e9;
  const double sigma = std::pow(scale_factor, k.octave);
  return (*pixel - k.pixel).squaredNorm() / (sigma * sigma);
}

// Median depth of the map points a keyframe sees (0 if it sees none).
double MedianSceneDepth(const Map& map, const KeyFrame& keyframe) {
  std::vector<double> depths;
  for (const MapPointId p : keyframe.point_of_keypoint)
    if (const MapPoint* point = p.valid() ? map.FindMapPoint(p) : nullptr)
      depths.push_back((keyframe.camera_from_world * point->position_world).z());
  if (depths.empty()) return 0.0;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  return depths[depths.size() / 2];
}

// ORB-SLAM's rotation consistency: the keypoint angle changes of true matches agree, so
// only matches in the three fullest histogram bins (each at least a tenth of the fullest)
// are kept.
std::vector<DescriptorMatch> RotationConsistent(const std::vector<DescriptorMatch>& matches,
                                                const std::vector<float>& angles_a, const std::vector<float>& angles_b,
                                                int bins) {
  constexpr double kTwoPi = 6.283185307179586;
  std::vector<std::vector<int>> histogram(bins);
  for (size_t i = 0; i < matches.size(); ++i) {
    double change = angles_b[matches[i].second] - angles_a[matches[i].first];
    change -= kTwoPi * std::floor(change / kTwoPi);
    histogram[std::min(bins - 1, static_cast<int>(change / kTwoPi * bins))].push_back(static_cast<int>(i));
  }
  std::vector<int> order(bins);
  for (int b = 0; b < bins; ++b) order[b] = b;
  std::stable_sort(order.begin(), order.end(),
                   [&](int x, int y) { return histogram[x].size() > histogram[y].size(); });
  const size_t fullest = histogram[order[0]].size();
  std::vector<int> kept;
  for (int rank = 0; rank < 3 && rank < bins; ++rank) {
    const std::vector<int>& bin = histogram[order[rank]];
    if (bin.empty() || bin.size() < 0.1 * fullest) break;
    kept.insert(kept.end(), bin.begin(), bin.end());
  }
  std::sort(kept.begin(), kept.end());
  std::vector<DescriptorMatch> out;
  for (const int i : kept) out.push_back(matches[i]);
  return out;
}

}  // namespace

int TriangulateNewPoints(const Camera& camera, Map* map, KeyFrameId keyframe, const std::vector<KeyFrameId>& neighbours,
                         const TriangulationOptions& options) {
  int created = 0;
  for (const KeyFrameId other : neighbours) {
    const KeyFrame& a = map->keyframe(keyframe);
    const KeyFrame& b = map->keyframe(other);
    // Free keypoints only: those without a map point yet.
    std::vector<int> free_a, free_b;
    std::vector<OrbDescriptor> descriptors_a, descriptors_b;
    std::vector<Eigen::Vector3d> bearings_a, bearings_b;
    std::vector<float> angles_a, angles_b;
    for (int i = 0; i < static_cast<int>(a.keypoints.size()); ++i) {
      if (a.point_of_keypoint[i].valid()) continue;
      free_a.push_back(i);
      descriptors_a.push_back(a.keypoints[i].descriptor);
      bearings_a.push_back(a.keypoints[i].bearing);
      angles_a.push_back(a.keypoints[i].angle_rad);
    }
    for (int i = 0; i < static_cast<int>(b.keypoints.size()); ++i) {
      if (b.point_of_keypoint[i].valid()) continue;
      free_b.push_back(i);
      descriptors_b.push_back(b.keypoints[i].descriptor);
      bearings_b.push_back(b.keypoints[i].bearing);
      angles_b.push_back(b.keypoints[i].angle_rad);
    }
    const Rigid3d b_from_a = b.camera_from_world * a.camera_from_world.Inverse();
    if (b_from_a.translation.norm() < 1e-9) continue;
    // A baseline that is short against the scene depth only lets points through whose
    // parallax is mostly matching error, and those are too close: a scale collapse.
    const double depth = MedianSceneDepth(*map, b);
    if (depth > 0 && b_from_a.translation.norm() < options.min_baseline_depth_ratio * depth) continue;
    const std::vector<DescriptorMatch> matches = RotationConsistent(
        MatchEpipolar(descriptors_a, bearings_a, descriptors_b, bearings_b, b_from_a, options.matching), angles_a,
        angles_b, options.orientation_bins);
    const Rigid3d world_from_a = a.camera_from_world.Inverse();
    const Eigen::Vector3d centre_b_in_a = b_from_a.Inverse().translation;
    // Collect first, then write: the references above stay valid while matching.
    std::vector<std::pair<std::pair<int, int>, Eigen::Vector3d>> accepted;
    for (const DescriptorMatch& m : matches) {
      const KeyPointObservation& ka = a.keypoints[free_a[m.first]];
      const KeyPointObservation& kb = b.keypoints[free_b[m.second]];
      // Midpoint of the closest approach of the two rays, in frame a.
      const Eigen::Vector3d d1 = ka.bearing, d2 = b_from_a.rotation.conjugate() * kb.bearing;
      Eigen::Matrix2d lhs;
      lhs << d1.dot(d1), -d1.dot(d2), d1.dot(d2), -d2.dot(d2);
      if (std::abs(lhs.determinant()) < 1e-12) continue;
      const Eigen::Vector2d s = lhs.inverse() * Eigen::Vector2d(d1.dot(centre_b_in_a), d2.dot(centre_b_in_a));
      if (s(0) <= 0 || s(1) <= 0) continue;
      const Eigen::Vector3d point_a = 0.5 * (s(0) * d1 + centre_b_in_a + s(1) * d2);
      const double parallax = std::acos(std::clamp(d1.dot(d2), -1.0, 1.0)) * kRadToDeg;
      if (parallax < options.min_parallax_deg) continue;
      // The two distances must agree with the two octaves (the point's size in each view).
      const double distance_ratio = (point_a - centre_b_in_a).norm() / point_a.norm();
      const double octave_ratio = std::pow(options.scale_factor, ka.octave - kb.octave);
      if (distance_ratio * options.max_scale_inconsistency < octave_ratio ||
          distance_ratio > octave_ratio * options.max_scale_inconsistency)
        continue;
      const Eigen::Vector3d world = world_from_a * point_a;
      if (Chi2(camera, a.camera_from_world, world, ka, options.scale_factor) > options.max_reprojection_chi2 ||
          Chi2(camera, b.camera_from_world, world, kb, options.scale_factor) > options.max_reprojection_chi2)
        continue;
      accepted.push_back({{free_a[m.first], free_b[m.second]}, world});
    }
    for (const auto& [indices, world] : accepted) {
      const OrbDescriptor descriptor = map->keyframe(keyframe).keypoints[indices.first].descriptor;
      const MapPointId point = map->AddMapPoint(world, descriptor, keyframe);
      map->AddObservation(keyframe, indices.first, point);
      map->AddObservation(other, indices.second, point);
      ++created;
    }
  }
  map->UpdateConnections(keyframe);
  for (const KeyFrameId other : neighbours) map->UpdateConnections(other);
  return created;
}

int CullRecentMapPoints(Map* map, KeyFrameId newest, const PointCullingOptions& options) {
  std::vector<MapPointId> doomed;
  for (const auto& [id, point] : map->map_points()) {
    if (!point.reference.valid()) continue;
    const int64_t age = static_cast<int64_t>(newest.value()) - static_cast<int64_t>(point.reference.value());
    if (age < 0 || age > options.recent_keyframes) continue;
    const bool rarely_found =
        point.times_visible > 0 && point.times_found < options.min_found_ratio * point.times_visible;
    const bool unconfirmed =
        age >= options.settle_keyframes && static_cast<int>(point.observations.size()) < options.min_observations;
    if (rarely_found || unconfirmed) doomed.push_back(id);
  }
  std::set<KeyFrameId> touched;
  for (const MapPointId p : doomed) {
    for (const auto& [k, index] : map->map_point(p).observations) touched.insert(k);
    map->EraseMapPoint(p);
  }
  for (const KeyFrameId k : touched) map->UpdateConnections(k);
  return static_cast<int>(doomed.size());
}

int CullRedundantKeyFrames(Map* map, KeyFrameId newest, const std::set<KeyFrameId>& keep,
                           const KeyFrameCullingOptions& options,
                           const std::function<void(const KeyFrame&)>& before_erase) {
  const KeyFrameId root = map->keyframes().begin()->first;
  // Octaves of every observation are read for every point of every candidate: look the
  // keyframes up by id once, not in the map's tree each time (about 150k reads a keyframe).
  std::vector<const KeyFrame*> by_id;
  const auto refresh = [&] {
    by_id.assign(static_cast<size_t>(map->keyframes().rbegin()->first.value()) + 1, nullptr);
    for (const auto& [id, kf] : map->keyframes()) by_id[static_cast<size_t>(id.value())] = &kf;
  };
  refresh();
  int erased = 0;
  for (const KeyFrameId k : map->CovisibleKeyFrames(newest)) {
    if (k == root || k == newest || keep.count(k) || !map->HasKeyFrame(k)) continue;
    const KeyFrame& kf = map->keyframe(k);
    if (!kf.loop_edges.empty() || !kf.parent.valid()) continue;  // its frames need a parent to move to
    int points = 0, redundant = 0;
    for (size_t i = 0; i < kf.point_of_keypoint.size(); ++i) {
      const MapPointId p = kf.point_of_keypoint[i];
      if (!p.valid()) continue;
      ++points;
      int observers = 0;
      for (const auto& [other, index] : map->map_point(p).observations)
        if (other != k && by_id[static_cast<size_t>(other.value())]->keypoints[index].octave <= kf.keypoints[i].octave + 1)
          ++observers;
      redundant += observers >= options.observers;
    }
    if (points == 0 || redundant <= options.redundancy * points) continue;
    bool markers_elsewhere = true;
    for (const KeyFrameMarker& marker : kf.markers) {
      int observers = 0;
      for (const auto& [other_id, other] : map->keyframes())
        if (other_id != k)
          observers += std::any_of(other.markers.begin(), other.markers.end(),
                                   [&](const KeyFrameMarker& o) { return o.id == marker.id; });
      markers_elsewhere = markers_elsewhere && observers >= options.observers;
    }
    if (!markers_elsewhere) continue;
    before_erase(kf);
    const std::vector<KeyFrameId> neighbours = map->CovisibleKeyFrames(k);
    std::vector<MapPointId> seen;
    for (const MapPointId p : kf.point_of_keypoint)
      if (p.valid()) seen.push_back(p);
    map->EraseKeyFrame(k);
    for (const MapPointId p : seen)
      if (const MapPoint* point = map->FindMapPoint(p); point && point->observations.size() < 2) map->EraseMapPoint(p);
    for (const KeyFrameId n : neighbours) map->UpdateConnections(n);
    refresh();
    ++erased;
  }
  return erased;
}

namespace {

// Bundle adjustment of the `local` keyframes (free, except the gauge) with every point they
// see, the keyframes in `fixed` holding the window, and in a metric map the registered
// markers they see. Writes values back and drops the observations the solve cannot explain.
// The corner factors of the registered anchors the window's keyframes see, and which of
// those markers stay fixed.
void AddMarkerFactors(const Map& map, const std::vector<KeyFrameId>& order, const FlatMap<KeyFrameId, int>& slot,
                      bool any_fixed, JointBundleProblem* problem, std::vector<int>* marker_ids,
                      std::vector<std::pair<KeyFrameId, int>>* marker_keys) {
  std::map<int, int> marker_slot, seen;
  for (const KeyFrameId k : order) {
    const std::vector<KeyFrameMarker>& markers = map.keyframe(k).markers;
    for (size_t j = 0; j < markers.size(); ++j) {
      const auto it = map.markers().find(markers[j].id);
      if (it == map.markers().end() || !it->second.registered) continue;
      if (!marker_slot.count(markers[j].id)) {
        marker_slot[markers[j].id] = static_cast<int>(marker_ids->size());
        marker_ids->push_back(markers[j].id);
        problem->world_from_marker.push_back(it->second.world_from_marker);
        problem->side_m.push_back(it->second.side_m);
      }
      MarkerCornerObservation o;
      o.camera = slot.at(k);
      o.marker = marker_slot.at(markers[j].id);
      o.corners_px = markers[j].corners_px;
      o.weight = markers[j].weight;
      problem->marker_observations.push_back(o);
      marker_keys->push_back({k, static_cast<int>(j)});
      ++seen[markers[j].id];
    }
  }
  // Staged marker layout: a marker is free once two keyframes of a held window see it.
  for (const int id : *marker_ids) problem->marker_fixed.push_back(!any_fixed || seen[id] < 2);
}

LocalBundleResult AdjustKeyFrames(const Camera& camera, Map* map, const std::vector<KeyFrameId>& local,
                                  std::set<KeyFrameId> fixed, const LocalBundleOptions& options) {
  LocalBundleResult result;
  const KeyFrameId gauge = map->keyframes().begin()->first;
  // The window's points, sorted and unique (as a std::set would hold them), each looked up once.
  std::vector<MapPointId> point_ids;
  for (const KeyFrameId k : local)
    for (const MapPointId p : map->keyframe(k).point_of_keypoint)
      if (p.valid()) point_ids.push_back(p);
  std::sort(point_ids.begin(), point_ids.end());
  point_ids.erase(std::unique(point_ids.begin(), point_ids.end()), point_ids.end());
  std::vector<const MapPoint*> points;
  points.reserve(point_ids.size());
  for (const MapPointId p : point_ids) points.push_back(&map->map_point(p));
  for (const MapPoint* p : points)
    for (const auto& [k, index] : p->observations)
      if (std::find(local.begin(), local.end(), k) == local.end()) fixed.insert(k);
  for (const KeyFrameId k : local) fixed.erase(k);

  std::vector<KeyFrameId> order = local;
  order.insert(order.end(), fixed.begin(), fixed.end());
  JointBundleProblem problem;
  FlatMap<KeyFrameId, int> slot;
  std::vector<const KeyFrame*> keyframe_of_slot;
  bool any_fixed = false;
  for (const KeyFrameId k : order) {
    slot[k] = static_cast<int>(problem.camera_from_world.size());
    keyframe_of_slot.push_back(&map->keyframe(k));
    problem.camera_from_world.push_back(map->keyframe(k).camera_from_world);
    problem.camera_fixed.push_back(fixed.count(k) > 0 || k == gauge);
    any_fixed = any_fixed || problem.camera_fixed.back();
  }
  std::array<double, 16> sigma_of_octave;
  for (int octave = 0; octave < 16; ++octave) sigma_of_octave[octave] = std::pow(1.2, octave);
  std::vector<std::pair<KeyFrameId, MapPointId>> observation_keys;
  // Observations the cameras cannot project (a point behind one of them) would fail the
  // whole solve: they stay out of it and are dropped with the outliers.
  std::vector<std::pair<KeyFrameId, MapPointId>> unprojectable;
  for (size_t i = 0; i < point_ids.size(); ++i) {
    const MapPoint& p = *points[i];
    problem.points.push_back(p.position_world);
    for (const auto& [k, index] : p.observations) {
      const int s = slot.at(k);
      const Eigen::Vector3d in_camera = problem.camera_from_world[s] * p.position_world;
      if (in_camera.z() <= 0 || !camera.Project(in_camera)) {
        unprojectable.push_back({k, point_ids[i]});
        continue;
      }
      const KeyPointObservation& kp = keyframe_of_slot[s]->keypoints[index];
      const double sigma = kp.octave >= 0 && kp.octave < 16 ? sigma_of_octave[kp.octave] : std::pow(1.2, kp.octave);
      problem.point_observations.push_back({s, static_cast<int>(i), kp.pixel, sigma});
      observation_keys.push_back({k, point_ids[i]});
    }
  }
  problem.point_fixed.assign(problem.points.size(), false);
  // Marker factors enter only once the map is metric: before, metre-valued corners would
  // fight the arbitrary scale.
  std::vector<int> marker_ids;
  std::vector<std::pair<KeyFrameId, int>> marker_keys;  // keyframe, index in its markers
  if (map->metric()) AddMarkerFactors(*map, order, slot, any_fixed, &problem, &marker_ids, &marker_keys);
  JointBundleOptions joint;
  joint.points = options.bundle;
  joint.markers = options.markers;
  const JointBundleSummary summary = SolveJointBundle(camera, &problem, joint);
  if (!summary.usable) return result;
  for (const KeyFrameId k : local) {
    if (k == gauge) continue;
    map->mutable_keyframe(k).camera_from_world = problem.camera_from_world[slot.at(k)];
    ++result.free_keyframes;
  }
  result.fixed_keyframes = static_cast<int>(fixed.size());
  for (size_t i = 0; i < point_ids.size(); ++i) map->mutable_map_point(point_ids[i]).position_world = problem.points[i];
  for (size_t i = 0; i < marker_ids.size(); ++i)
    map->mutable_marker(marker_ids[i]).world_from_marker = problem.world_from_marker[i];
  result.points = static_cast<int>(point_ids.size());
  result.markers = static_cast<int>(marker_ids.size());
  // The solver reports; the tracker (here) edits structure: drop outlier observations.
  for (size_t i = 0; i < observation_keys.size(); ++i) {
    if (summary.point_chi2[i] <= options.chi2_threshold) continue;
    map->RemoveObservation(observation_keys[i].first, observation_keys[i].second);
    ++result.removed_observations;
  }
  for (const auto& [k, p] : unprojectable) {
    map->RemoveObservation(k, p);
    ++result.removed_observations;
  }
  // Marker observations the graph cannot explain leave their keyframe (back to front so
  // that the indices stay valid).
  for (size_t i = marker_keys.size(); i-- > 0;) {
    if (summary.marker_rms_px[i] <= options.max_marker_rms_px) continue;
    std::vector<KeyFrameMarker>& markers = map->mutable_keyframe(marker_keys[i].first).markers;
    markers.erase(markers.begin() + marker_keys[i].second);
    ++result.removed_marker_observations;
  }
  for (const MapPointId p : point_ids)
    if (const MapPoint* point = map->FindMapPoint(p); point && point->observations.size() < 2) map->EraseMapPoint(p);
  for (const KeyFrameId k : local) map->UpdateConnections(k);
  map->BumpRevision();
  return result;
}

}  // namespace

LocalBundleResult LocalBundleAdjustment(const Camera& camera, Map* map, KeyFrameId keyframe,
                                        const LocalBundleOptions& options) {
  std::vector<KeyFrameId> local = {keyframe};
  for (const KeyFrameId k : map->CovisibleKeyFrames(keyframe)) {
    if (static_cast<int>(local.size()) >= options.max_local_keyframes) break;
    local.push_back(k);
  }
  std::set<KeyFrameId> fixed;
  if (map->metric()) {
    // Markers link keyframes that share no points (a marker-seeded map before ORB points):
    // the temporal neighbours join the window, the keyframe before them holds it.
    auto it = map->keyframes().find(keyframe);
    for (int n = 0; n < options.temporal_neighbours && it != map->keyframes().begin(); ++n) {
      --it;
      if (std::find(local.begin(), local.end(), it->first) == local.end()) local.push_back(it->first);
    }
    if (it != map->keyframes().begin()) fixed.insert(std::prev(it)->first);
  }
  return AdjustKeyFrames(camera, map, local, fixed, options);
}

LocalBundleResult GlobalBundleAdjustment(const Camera& camera, Map* map, const LocalBundleOptions& options) {
  std::vector<KeyFrameId> all;
  for (const auto& [id, kf] : map->keyframes()) all.push_back(id);
  return AdjustKeyFrames(camera, map, all, {}, options);
}

}  // namespace monotag
