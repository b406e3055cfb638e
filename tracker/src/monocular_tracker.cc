#include "monotag/tracker/monocular_tracker.h"

#include <opencv2/calib3d.hpp>
#include <set>

#include "monotag/frontend/orb_matcher.h"

namespace monotag {

MonocularTracker::MonocularTracker(const Camera& camera, const MonocularTrackerOptions& options)
    : camera_(camera), options_(options), extractor_(options.orb) {}

KeyFrameId MonocularTracker::MakeKeyFrame(Map* map, const PendingFrame& frame, const Rigid3d& camera_from_world) {
  KeyFrame kf;
  kf.frame = FrameId(frame.frame);
  kf.timestamp_ns = frame.timestamp_ns;
  kf.camera_from_world = camera_from_world;
  const OrbFeatures& f = frame.features;
  for (size_t i = 0; i < f.keypoints.size(); ++i)
    kf.keypoints.push_back({f.keypoints[i].pixel, f.bearings[i], f.keypoints[i].octave, f.keypoints[i].angle_rad,
                            f.descriptors[i]});
  const KeyFrameId id = map->AddKeyFrame(std::move(kf));
  map->SetFrameAnchor(FrameId(frame.frame), {id, Rigid3d()});
  return id;
}

std::vector<MapPointId> MonocularTracker::LocalPoints(const Map& map) const {
  return LocalPointsAround(map, reference_keyframe_);
}

std::vector<MapPointId> MonocularTracker::LocalPointsAround(const Map& map, KeyFrameId centre) const {
  std::vector<KeyFrameId> local = {centre};
  for (const KeyFrameId k : map.CovisibleKeyFrames(centre)) {
    if (local.size() >= 12) break;
    local.push_back(k);
  }
  std::set<MapPointId> points;
  for (const KeyFrameId k : local)
    for (const MapPointId p : map.keyframe(k).point_of_keypoint)
      if (p.valid()) points.insert(p);
  return std::vector<MapPointId>(points.begin(), points.end());
}

void MonocularTracker::ProcessFrame(int64_t frame, TimestampNs timestamp_ns, const Image& gray) {
  PendingFrame current{frame, timestamp_ns, extractor_.Extract(gray, nullptr, &camera_)};
  TrackedFrame record;
  record.frame = frame;
  record.timestamp_ns = timestamp_ns;
  if (tracking_) {
    Track(current, &record);
  } else {
    TryInitialize(current, &record);
  }
  frames_.push_back(record);
}

void MonocularTracker::TryInitialize(const PendingFrame& current, TrackedFrame* record) {
  record->reason = "not_initialized";
  if (!init_reference_ || current.frame - init_reference_->frame > options_.max_initialization_gap) {
    if (static_cast<int>(current.features.keypoints.size()) >= options_.min_initialization_matches)
      init_reference_ = current;
    else
      init_reference_.reset();
    record->reason = "too_few_features";
    return;
  }
  const auto matches = MatchBruteForce(init_reference_->features.descriptors, current.features.descriptors);
  if (static_cast<int>(matches.size()) < options_.min_initialization_matches) {
    init_reference_ = current;  // the view changed too much: start over from here
    record->reason = "too_few_matches";
    return;
  }
  std::vector<Eigen::Vector2d> first, second;
  for (const auto& m : matches) {
    first.push_back(init_reference_->features.keypoints[m.first].pixel);
    second.push_back(current.features.keypoints[m.second].pixel);
  }
  const TwoViewResult two_view = InitializeTwoView(camera_, first, second, options_.initialization);
  if (!two_view.success) {
    record->reason = "initialization_" + two_view.reason;  // under-constrained: no pose
    return;
  }
  Map& map = atlas_.CreateMap();
  const int map_index = static_cast<int>(atlas_.maps().size()) - 1;
  if (map_index > 0) events_.push_back({"new_map", current.frame, current.timestamp_ns, map_index, "after a loss"});
  const KeyFrameId k0 = MakeKeyFrame(&map, *init_reference_, Rigid3d());
  const KeyFrameId k1 = MakeKeyFrame(&map, current, two_view.second_from_first);
  for (size_t i = 0; i < matches.size(); ++i) {
    if (!two_view.triangulated[i]) continue;
    const MapPointId p = map.AddMapPoint(two_view.points[i], init_reference_->features.descriptors[matches[i].first], k0);
    map.AddObservation(k0, matches[i].first, p);
    map.AddObservation(k1, matches[i].second, p);
  }
  map.UpdateConnections(k0);
  map.UpdateConnections(k1);
  LocalBundleAdjustment(camera_, &map, k1, options_.local_bundle);
  events_.push_back({"initialization", current.frame, current.timestamp_ns, map_index,
                     two_view.model + ", " + std::to_string(two_view.num_points) + " points, parallax " +
                         std::to_string(two_view.parallax_deg) + " deg, from frame " +
                         std::to_string(init_reference_->frame)});
  // The reference frame's pose is a measurement too (its keyframe): publish it.
  for (TrackedFrame& earlier : frames_) {
    if (earlier.frame != init_reference_->frame) continue;
    earlier.map = map_index;
    earlier.reason = "ok";
  }
  record->map = map_index;
  record->reason = "ok";
  record->inliers = two_view.num_points;
  tracking_ = true;
  reference_keyframe_ = k1;
  reference_tracked_ = two_view.num_points;
  frames_since_keyframe_ = 0;
  lost_frames_ = 0;
  last_pose_ = map.keyframe(k1).camera_from_world;
  velocity_ = last_pose_ * map.keyframe(k0).camera_from_world.Inverse();
  init_reference_.reset();
}

FrameTrackingResult MonocularTracker::Relocalize(const Map& map, const PendingFrame& current,
                                                KeyFrameId* keyframe) const {
  FrameTrackingResult failed;
  failed.reason = "relocalization_failed";
  int tried = 0;
  for (auto it = map.keyframes().rbegin(); it != map.keyframes().rend() && tried < options_.relocalization_keyframes;
       ++it, ++tried) {
    const KeyFrame& kf = it->second;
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
    if (static_cast<int>(object.size()) < options_.min_relocalization_inliers) continue;
    cv::Mat rvec, tvec;
    std::vector<int> inliers;
    const double threshold = 2.0 / camera_.fx();
    if (!cv::solvePnPRansac(object, image, cv::Matx33d::eye(), cv::noArray(), rvec, tvec, false, 200, threshold, 0.99,
                            inliers, cv::SOLVEPNP_EPNP) ||
        static_cast<int>(inliers.size()) < options_.min_relocalization_inliers)
      continue;
    cv::Matx33d r;
    cv::Rodrigues(rvec, r);
    Eigen::Matrix3d rotation;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) rotation(i, j) = r(i, j);
    const Rigid3d guess(Eigen::Quaterniond(rotation),
                        Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
    *keyframe = kf.id;
    FrameTrackingResult result = TrackFrame(camera_, map, LocalPointsAround(map, kf.id), current.features, guess,
                                            options_.tracking);
    if (result.ok) return result;
  }
  return failed;
}

void MonocularTracker::Track(const PendingFrame& current, TrackedFrame* record) {
  Map& map = *atlas_.current();
  const int map_index = static_cast<int>(atlas_.maps().size()) - 1;
  // After lost frames the motion model predicts nothing: only relocalisation may resume.
  FrameTrackingResult tracked;
  if (lost_frames_ == 0) {
    tracked = TrackFrame(camera_, map, LocalPoints(map), current.features, velocity_ * last_pose_, options_.tracking);
  }
  if (!tracked.ok) {
    KeyFrameId keyframe;
    FrameTrackingResult relocalized = Relocalize(map, current, &keyframe);
    if (relocalized.ok) {
      events_.push_back({"relocalization", current.frame, current.timestamp_ns, map_index,
                         std::to_string(relocalized.inliers) + " inliers against keyframe " +
                             std::to_string(keyframe.value())});
      reference_keyframe_ = keyframe;
      velocity_ = Rigid3d();  // no motion model across a gap
      last_pose_ = relocalized.camera_from_world;
      tracked = relocalized;
    } else if (tracked.reason.empty()) {
      tracked.reason = relocalized.reason;
    }
  }
  if (!tracked.ok) {
    record->reason = "lost_" + tracked.reason;
    if (++lost_frames_ > options_.max_lost_frames) {
      // A persistent loss: the next initialisation starts a new map.
      events_.push_back({"lost", current.frame, current.timestamp_ns, map_index,
                         std::to_string(lost_frames_) + " frames without tracking"});
      tracking_ = false;
      init_reference_.reset();
    }
    return;
  }
  lost_frames_ = 0;
  velocity_ = tracked.camera_from_world * last_pose_.Inverse();
  last_pose_ = tracked.camera_from_world;
  record->map = map_index;
  record->reason = "ok";
  record->inliers = tracked.inliers;
  ++frames_since_keyframe_;
  const bool need_keyframe = frames_since_keyframe_ >= options_.keyframe_interval ||
                             tracked.inliers < options_.keyframe_inlier_ratio * reference_tracked_;
  if (!need_keyframe) {
    map.SetFrameAnchor(FrameId(current.frame),
                       {reference_keyframe_,
                        tracked.camera_from_world * map.keyframe(reference_keyframe_).camera_from_world.Inverse()});
    return;
  }
  const KeyFrameId keyframe = MakeKeyFrame(&map, current, tracked.camera_from_world);
  for (const auto& [index, point] : tracked.inlier_matches)
    if (map.HasMapPoint(point) && !map.map_point(point).observations.count(keyframe))
      map.AddObservation(keyframe, index, point);
  map.UpdateConnections(keyframe);
  std::vector<KeyFrameId> neighbours = map.CovisibleKeyFrames(keyframe);
  if (static_cast<int>(neighbours.size()) > options_.triangulation_neighbours)
    neighbours.resize(options_.triangulation_neighbours);
  const int created = TriangulateNewPoints(camera_, &map, keyframe, neighbours, options_.triangulation);
  LocalBundleAdjustment(camera_, &map, keyframe, options_.local_bundle);
  events_.push_back({"keyframe", current.frame, current.timestamp_ns, map_index,
                     std::to_string(tracked.inliers) + " tracked, " + std::to_string(created) + " new points"});
  last_pose_ = map.keyframe(keyframe).camera_from_world;
  reference_keyframe_ = keyframe;
  reference_tracked_ = tracked.inliers;
  frames_since_keyframe_ = 0;
}

std::optional<Rigid3d> MonocularTracker::CameraFromWorld(const TrackedFrame& frame) const {
  if (frame.map < 0) return std::nullopt;
  return atlas_.maps()[frame.map]->FrameCameraFromWorld(FrameId(frame.frame));
}

}  // namespace monotag
