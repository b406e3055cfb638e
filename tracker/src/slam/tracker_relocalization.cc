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
  const auto index = place_index_.find(static_cast<int>(map.id().value()));
  if (index != place_index_.end() && options_.relocalization_places > 0) {
    std::vector<std::pair<double, KeyFrameId>> places;
    for (const auto& [k, score] : index->second.Scores(current.features.descriptors))
      if (map.HasKeyFrame(k) && std::find(recent.begin(), recent.end(), k) == recent.end()) places.push_back({score, k});
    std::stable_sort(places.begin(), places.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (size_t i = 0; i < places.size() && static_cast<int>(i) < options_.relocalization_places; ++i)
      if (FrameTrackingResult result = RelocalizeAgainst(map, current, places[i].second); result.ok) {
        *keyframe = places[i].second;
        return result;
      }
  }
  FrameTrackingResult failed;
  failed.reason = "relocalization_failed";
  return failed;
}

// EPnP RANSAC on the keyframe's map points matched to the frame, then tracking from there.
FrameTrackingResult MonocularTracker::RelocalizeAgainst(const Map& map, const PreparedFrame& current,
                                                       KeyFrameId id) const {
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
  if (static_cast<int>(object.size()) < options_.min_relocalization_inliers) return failed;
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  const double threshold = 2.0 / camera_.fx();
  if (!cv::solvePnPRansac(object, image, cv::Matx33d::eye(), cv::noArray(), rvec, tvec, false, 200, threshold, 0.99,
                          inliers, cv::SOLVEPNP_EPNP) ||
      static_cast<int>(inliers.size()) < options_.min_relocalization_inliers)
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
