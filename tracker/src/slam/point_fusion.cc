#include "slam/point_fusion.h"

#include <algorithm>
#include <cmath>

#include "monotag/frontend/orb_matcher.h"
#include "slam/frame_tracker.h"

namespace monotag {
namespace {

// The new keyframe's neighbourhood in a fixed order: its most covisible keyframes, then each
// one's most covisible, without repeats.
std::vector<KeyFrameId> FusionTargets(const Map& map, KeyFrameId keyframe, const PointFusionOptions& options) {
  std::vector<KeyFrameId> first = map.CovisibleKeyFrames(keyframe);
  if (static_cast<int>(first.size()) > options.neighbours) first.resize(options.neighbours);
  std::vector<KeyFrameId> targets = first;
  const auto listed = [&](KeyFrameId k) {
    return k == keyframe || std::find(targets.begin(), targets.end(), k) != targets.end();
  };
  for (const KeyFrameId k : first) {
    int added = 0;
    for (const KeyFrameId second : map.CovisibleKeyFrames(k)) {
      if (added >= options.second_neighbours) break;
      if (listed(second)) continue;
      targets.push_back(second);
      ++added;
    }
  }
  return targets;
}

// Whether a predicted pixel lies within the chi-square radius of a keypoint (octave sigma).
bool WithinChi2(const Eigen::Vector2d& pixel, const KeyPointObservation& keypoint, const PointFusionOptions& options) {
  const double sigma = std::pow(options.scale_factor, keypoint.octave);
  return (pixel - keypoint.pixel).squaredNorm() <= options.chi2_threshold * sigma * sigma;
}

// Whether `position` explains every observation of `point` (in front of each camera, within
// the chi-square radius of its keypoint): a merge must not leave an observation that the
// bundle adjustment cannot evaluate or would only drop.
bool ExplainsObservations(const Camera& camera, const Map& map, const Eigen::Vector3d& position,
                          const MapPoint& point, const PointFusionOptions& options) {
  for (const auto& [k, index] : point.observations) {
    const KeyFrame& kf = map.keyframe(k);
    const Eigen::Vector3d in_camera = kf.camera_from_world * position;
    if (in_camera.z() <= 0) return false;
    const auto pixel = camera.Project(in_camera);
    if (!pixel) return false;
    if (!WithinChi2(*pixel, kf.keypoints[index], options)) return false;
  }
  return true;
}

}  // namespace

PointFusionResult FuseNewPoints(const Camera& camera, Map* map, KeyFrameId keyframe,
                                const PointFusionOptions& options) {
  PointFusionResult result;
  std::vector<KeyFrameId> touched = {keyframe};
  ProjectionMatchOptions matching;
  matching.radius_px = std::sqrt(options.chi2_threshold);  // the chi-square radius at octave 0
  matching.scale_factor = options.scale_factor;
  matching.octave_tolerance = options.octave_tolerance;
  matching.max_distance = options.max_distance;
  matching.ratio = 1.0;  // the nearest descriptor wins, as in ORB-SLAM's fusion
  for (const KeyFrameId target : FusionTargets(*map, keyframe, options)) {
    ++result.targets;
    const KeyFrame& t = map->keyframe(target);
    // The new keyframe's points that the target does not observe yet, as of now (an
    // earlier target's merge may have replaced some).
    std::vector<ProjectedPoint> projected;
    std::vector<MapPointId> ids;
    std::vector<Eigen::Vector2d> pixels;
    for (const MapPointId id : map->keyframe(keyframe).point_of_keypoint) {
      if (!id.valid()) continue;
      const MapPoint& point = map->map_point(id);
      if (point.observations.count(target)) continue;
      const Eigen::Vector3d in_camera = t.camera_from_world * point.position_world;
      if (in_camera.z() <= 0) continue;
      const auto pixel = camera.Project(in_camera);
      if (!pixel || !camera.IsInImage(*pixel)) continue;
      int octave = 0;
      if (const auto ref = point.observations.find(point.reference); ref != point.observations.end()) {
        const KeyFrame& reference = map->keyframe(point.reference);
        const double reference_distance =
            (point.position_world - reference.camera_from_world.Inverse().translation).norm();
        octave = PredictedOctave(reference.keypoints[ref->second].octave, reference_distance, in_camera.norm(),
                                 options.scale_factor, options.min_octave);
      }
      projected.push_back({*pixel, octave, point.descriptor});
      ids.push_back(id);
      pixels.push_back(*pixel);
    }
    if (projected.empty()) continue;
    const std::vector<DescriptorMatch> matches =
        MatchByProjection(ToOrbKeypoints(t.keypoints, options.scale_factor), KeyPointDescriptors(t), projected, matching);
    for (const DescriptorMatch& m : matches) {
      const MapPointId id = ids[m.first];
      const int index = m.second;
      if (!map->HasMapPoint(id)) continue;  // merged away by an earlier match
      if (!WithinChi2(pixels[m.first], map->keyframe(target).keypoints[index], options)) continue;
      const MapPointId existing = map->keyframe(target).point_of_keypoint[index];
      if (!existing.valid()) {
        if (map->map_point(id).observations.count(target)) continue;
        map->AddObservation(target, index, id);
        ++result.observations;
        if (touched.back() != target) touched.push_back(target);
        continue;
      }
      if (existing == id) continue;
      const MapPoint& a = map->map_point(id);
      const MapPoint& b = map->map_point(existing);
      // The better observed point stays (the older on a tie), where it explains the other's
      // observations too.
      const bool keep_existing = b.observations.size() > a.observations.size() ||
                                 (b.observations.size() == a.observations.size() && existing < id);
      const MapPoint& kept = keep_existing ? b : a;
      const MapPoint& dropped = keep_existing ? a : b;
      if (!ExplainsObservations(camera, *map, kept.position_world, dropped, options)) continue;
      if (keep_existing) {
        map->ReplaceMapPoint(id, existing);
      } else {
        map->ReplaceMapPoint(existing, id);
      }
      ++result.merged;
      if (touched.back() != target) touched.push_back(target);
    }
  }
  // The new keyframe and the targets that changed; other observers of a merged point keep
  // their covisibility weights until their next update (a local BA window, a later fusion).
  for (const KeyFrameId k : touched) map->UpdateConnections(k);
  return result;
}

}  // namespace monotag
