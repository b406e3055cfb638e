#include "slam/frame_tracker.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "monotag/backend/point_bundle_adjustment.h"
#include "monotag/core/flat_map.h"
#include "monotag/frontend/orb_matcher.h"

namespace monotag {

std::vector<KeyPointObservation> ToKeyPointObservations(const OrbFeatures& features) {
  std::vector<KeyPointObservation> keypoints;
  keypoints.reserve(features.keypoints.size());
  for (size_t i = 0; i < features.keypoints.size(); ++i)
    keypoints.push_back({features.keypoints[i].pixel, features.bearings[i], features.keypoints[i].octave,
                         features.keypoints[i].angle_rad, features.descriptors[i]});
  return keypoints;
}

std::vector<OrbKeypoint> ToOrbKeypoints(const std::vector<KeyPointObservation>& keypoints, double scale_factor) {
  std::vector<OrbKeypoint> out;
  out.reserve(keypoints.size());
  for (const KeyPointObservation& k : keypoints) {
    OrbKeypoint kp;
    kp.pixel = k.pixel;
    kp.octave = k.octave;
    kp.angle_rad = k.angle_rad;
    kp.scale = static_cast<float>(std::pow(scale_factor, k.octave));
    out.push_back(kp);
  }
  return out;
}

int PredictedOctave(int reference_octave, double reference_distance, double distance, double scale_factor,
                    int min_octave) {
  const double shift = std::log(reference_distance / distance) / std::log(scale_factor);
  return std::max(min_octave, reference_octave + static_cast<int>(std::lround(shift)));
}

FrameTrackingResult TrackFrame(const Camera& camera, const Map& map, const std::vector<MapPointId>& candidates,
                               const OrbFeatures& features, const Rigid3d& predicted_camera_from_world,
                               const FrameTrackingOptions& options, const std::vector<MapPoint*>* resolved) {
  FrameTrackingResult result;
  result.camera_from_world = predicted_camera_from_world;
  const Eigen::Vector3d predicted_centre = predicted_camera_from_world.Inverse().translation;

  std::vector<ProjectedPoint> projected;
  std::vector<MapPointId> projected_ids;
  // The few reference keyframes of the candidates, looked up and inverted once each.
  struct Reference {
    const KeyFrame* keyframe = nullptr;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  };
  FlatMap<KeyFrameId, Reference> references;
  for (size_t c = 0; c < candidates.size(); ++c) {
    const MapPointId id = candidates[c];
    const MapPoint& point = resolved ? *(*resolved)[c] : map.map_point(id);
    const auto pixel = camera.Project(predicted_camera_from_world * point.position_world);
    if (!pixel || !camera.IsInImage(*pixel)) continue;
    // Scale prediction: the point's octave in its reference keyframe, shifted by the change
    // of distance (one octave per factor 1.2).
    int octave = 0;
    if (point.observations.count(point.reference) && map.HasKeyFrame(point.reference)) {
      Reference& reference = references[point.reference];
      if (!reference.keyframe) {
        reference.keyframe = &map.keyframe(point.reference);
        reference.centre = reference.keyframe->camera_from_world.Inverse().translation;
      }
      const double reference_distance = (point.position_world - reference.centre).norm();
      const double distance = (point.position_world - predicted_centre).norm();
      octave = PredictedOctave(reference.keyframe->keypoints[point.observations.at(point.reference)].octave,
                               reference_distance, distance, options.scale_factor, options.min_octave);
    }
    projected.push_back({*pixel, octave, point.descriptor});
    projected_ids.push_back(id);
  }
  result.visible = projected_ids;
  ProjectionMatchOptions match_options;
  match_options.radius_px = options.search_radius_px;
  match_options.scale_factor = options.scale_factor;
  const std::vector<DescriptorMatch> matches =
      MatchByProjection(features.keypoints, features.descriptors, projected, match_options);
  result.matches = static_cast<int>(matches.size());
  if (result.matches < options.min_inliers) {
    result.reason = "too_few_matches";
    return result;
  }

  // Pose-only rounds: solve, drop chi-square outliers, solve again on the rest.
  std::vector<Eigen::Vector3d> points;
  std::vector<PointObservation> all;
  for (const DescriptorMatch& m : matches) {
    const OrbKeypoint& k = features.keypoints[m.second];
    all.push_back({0, static_cast<int>(points.size()), k.pixel, std::pow(options.scale_factor, k.octave)});
    points.push_back(map.map_point(projected_ids[m.first]).position_world);
  }
  std::vector<bool> inlier(all.size(), true);
  std::vector<Rigid3d> cameras = {predicted_camera_from_world};
  for (int round = 0; round < options.rounds; ++round) {
    std::vector<PointObservation> used;
    for (size_t i = 0; i < all.size(); ++i)
      if (inlier[i]) used.push_back(all[i]);
    if (static_cast<int>(used.size()) < options.min_inliers) break;
    PointBundleOptions bundle;
    bundle.max_iterations = 10;
    SolvePointBundle(camera, &cameras, &points, {false}, std::vector<bool>(points.size(), true), used, bundle);
    // Re-classify every match against the new pose, so early outliers can come back.
    const std::vector<bool> solved_with = inlier;
    for (size_t i = 0; i < all.size(); ++i) {
      const auto pixel = camera.Project(cameras[0] * points[all[i].point]);
      const double chi2 = pixel ? (*pixel - all[i].pixel).squaredNorm() / (all[i].sigma_px * all[i].sigma_px) : 1e9;
      inlier[i] = chi2 <= options.chi2_threshold;
    }
    // The same set again would give the same pose: the rounds have converged.
    if (inlier == solved_with) break;
  }
  result.camera_from_world = cameras[0];
  for (size_t i = 0; i < all.size(); ++i) {
    if (!inlier[i]) continue;
    result.inlier_matches.push_back({matches[i].second, projected_ids[matches[i].first]});
  }
  result.inliers = static_cast<int>(result.inlier_matches.size());
  result.ok = result.inliers >= options.min_inliers;
  result.reason = result.ok ? "ok" : "too_few_inliers";
  return result;
}

double RevisitShare(const Map& map, const FrameTrackingResult& tracked, TimestampNs now_ns, double age_s) {
  if (tracked.inlier_matches.empty()) return 0.0;
  int old = 0;
  for (const auto& [index, p] : tracked.inlier_matches)
    if (const MapPoint* point = map.FindMapPoint(p))
      old += std::any_of(point->observations.begin(), point->observations.end(), [&](const auto& observation) {
        return MadeBefore(map.keyframe(observation.first), now_ns, age_s);
      });
  return static_cast<double>(old) / tracked.inlier_matches.size();
}

std::pair<KeyFrameId, int> MostSharedKeyFrame(const Map& map, const FrameTrackingResult& tracked) {
  std::map<KeyFrameId, int> shared;
  for (const auto& [index, p] : tracked.inlier_matches)
    if (const MapPoint* point = map.FindMapPoint(p))
      for (const auto& [k, keypoint] : point->observations) ++shared[k];
  std::pair<KeyFrameId, int> best{KeyFrameId(), 0};
  for (const auto& [k, count] : shared)
    if (count >= best.second) best = {k, count};
  return best;
}

}  // namespace monotag
