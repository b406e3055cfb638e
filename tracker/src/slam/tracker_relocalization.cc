// Relocalisation after a loss: the recent keyframes, then place-recognition candidates.

#include "monotag/tracker/monocular_tracker.h"

#include <opencv2/calib3d.hpp>
#include <algorithm>

#include "monotag/frontend/orb_matcher.h"
#include "slam/tracker_parts.h"

namespace monotag {

FrameTrackingResult MonocularTracker::Relocalize(const Map& map, const PreparedFrame& current,
                                                KeyFrameId* keyframe) const {
  // The most recent keyframes (a short gap), then, only if none of them places the frame,
  // those place recognition finds most like it (the camera came back somewhere mapped long
  // ago).
  std::vector<KeyFrameId> recent;
  for (auto it = map.keyframes().rbegin();
       it != map.keyframes().rend() && static_cast<int>(recent.size()) < options_.relocalization_keyframes; ++it)
    recent.push_back(it->first);
  for (const KeyFrameId id : recent)
    if (FrameTrackingResult result = RelocalizeAgainst(map, current, id); result.ok) {
      *keyframe = id;
      return result;
    }
  if (FrameTrackingResult result = RelocalizeByPlaces(map, current, recent, options_.relocalization_places, keyframe);
      result.ok)
    return result;
  FrameTrackingResult failed;
  failed.reason = "relocalization_failed";
  return failed;
}

FrameTrackingResult MonocularTracker::RelocalizeByPlaces(const Map& map, const PreparedFrame& current,
                                                        const std::vector<KeyFrameId>& tried, int places_to_try,
                                                        KeyFrameId* keyframe) const {
  const auto index = place_index_.find(static_cast<int>(map.id().value()));
  if (index != place_index_.end() && places_to_try > 0) {
    std::vector<std::pair<double, KeyFrameId>> places;
    for (const auto& [k, score] : index->second.Scores(current.features.descriptors))
      if (map.HasKeyFrame(k) && std::find(tried.begin(), tried.end(), k) == tried.end()) places.push_back({score, k});
    std::stable_sort(places.begin(), places.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (size_t i = 0; i < places.size() && static_cast<int>(i) < places_to_try; ++i)
      if (FrameTrackingResult result = RelocalizeAgainst(map, current, places[i].second); result.ok) {
        *keyframe = places[i].second;
        return result;
      }
  }
  FrameTrackingResult failed;
  failed.reason = "relocalization_failed";
  return failed;
}

bool MonocularTracker::ResumeInAnotherMap(const PreparedFrame& current, TrackedFrame* record) {
  if (options_.relocalization_other_map_places <= 0) return false;
  // Metric maps first (they are what gets published), the latest first among each kind.
  std::vector<int> order;
  for (int metric = 1; metric >= 0; --metric)
    for (int m = static_cast<int>(atlas_.maps().size()) - 1; m >= 0; --m) {
      const Map& map = *atlas_.maps()[m];
      if ((tracking_ && m == current_map_) || map.keyframes().empty() || map.metric() != (metric == 1)) continue;
      order.push_back(m);
    }
  for (const int m : order) {
    const Map& map = *atlas_.maps()[m];
    KeyFrameId keyframe;
    FrameTrackingResult found =
        RelocalizeByPlaces(map, current, {}, options_.relocalization_other_map_places, &keyframe);
    if (!found.ok) continue;
    std::string source = "orb";
    if (map.metric() && !current.markers.empty() && !RefineWithAnchors(map, current, &found, &source, record)) continue;
    const std::string left = current_map_ >= 0 && current_map_ != m ? ", lost in " + MapName(current_map_) : "";
    Emit(EventType::kRelocalization, current, m,
         std::to_string(found.inliers) + " inliers against keyframe " + std::to_string(keyframe.value()) + left);
    Map& target = *atlas_.maps()[m];
    target.SetFrameAnchor(FrameId(current.frame),
                          {keyframe, found.camera_from_world * target.keyframe(keyframe).camera_from_world.Inverse()});
    CountVisibility(target, found);
    record->map = m;
    record->reason = "ok";
    record->source = source;
    record->inliers = found.inliers;
    SetSupport(target, current, found.inlier_matches, found.camera_from_world, record);
    StartTracking(m, keyframe, found.inliers, found.camera_from_world);
    return true;
  }
  return false;
}

// EPnP RANSAC on the keyframe's map points matched to the frame, then tracking from there.
FrameTrackingResult MonocularTracker::RelocalizeAgainst(const Map& map, const PreparedFrame& current, KeyFrameId id,
                                                       std::optional<int> min_consensus) const {
  const int consensus = min_consensus.value_or(options_.min_relocalization_inliers);
  FrameTrackingResult failed;
  failed.reason = "relocalization_failed";
  const KeyFrame& kf = map.keyframe(id);
  std::vector<OrbDescriptor> descriptors;
  std::vector<MapPointId> points;
  for (size_t i = 0; i < kf.keypoints.size(); ++i) {
    if (!kf.point_of_keypoint[i].valid() || !map.HasMapPoint(kf.point_of_keypoint[i])) continue;
    descriptors.push_back(kf.keypoints[i].descriptor);
    points.push_back(kf.point_of_keypoint[i]);
  }
  const auto matches = MatchBruteForce(descriptors, current.features.descriptors);
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const auto& m : matches) {
    const Eigen::Vector3d& b = current.features.bearings[m.second];
    if (b.z() < 0.2) continue;  // normalised coordinates need rays in front
    const Eigen::Vector3d& x = map.map_point(points[m.first]).position_world;
    object.emplace_back(x.x(), x.y(), x.z());
    image.emplace_back(b.x() / b.z(), b.y() / b.z());
  }
  if (static_cast<int>(object.size()) < consensus) return failed;
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  const double threshold = 2.0 / camera_.fx();
  if (!cv::solvePnPRansac(object, image, cv::Matx33d::eye(), cv::noArray(), rvec, tvec, false, 200, threshold, 0.99,
                          inliers, cv::SOLVEPNP_EPNP) ||
      static_cast<int>(inliers.size()) < consensus)
    return failed;
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  Eigen::Matrix3d rotation;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rotation(i, j) = r(i, j);
  const Rigid3d guess(Eigen::Quaterniond(rotation),
                      Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
  return TrackFrame(camera_, map, LocalPointsAround(map, id), current.features, guess, options_.tracking);
}

}  // namespace monotag
