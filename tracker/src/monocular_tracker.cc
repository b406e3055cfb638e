#include "monotag/tracker/monocular_tracker.h"

#include <opencv2/calib3d.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>

#include "monotag/frontend/orb_matcher.h"
#include "monotag/tracker/interval_closure.h"
#include "monotag/tracker/map_merging.h"
#include "monotag/tracker/pose_support.h"

namespace monotag {

MonocularTracker::MonocularTracker(const Camera& camera, const MonocularTrackerOptions& options)
    : camera_(camera), options_(options), extractor_(options.orb) {}

void MonocularTracker::SetSupport(const Map& map, const PendingFrame& frame,
                                  const std::vector<std::pair<int, MapPointId>>& matches,
                                  const Rigid3d& camera_from_world, TrackedFrame* record) const {
  SupportMeter meter;
  meter.AddPoints(camera_, map, frame.features.keypoints, matches, camera_from_world, options_.orb.scale_factor);
  if (!record->marker_ids.empty()) {
    int visible = 0;
    for (const KeyFrameMarker& m : frame.markers) {
      const auto it = map.markers().find(m.id);
      visible += it != map.markers().end() && it->second.registered;
    }
    meter.AddAnchors(static_cast<int>(record->marker_ids.size()), visible, record->marker_rms_px);
  }
  SupportOptions options;
  options.full_orb_support = options_.keyframe_min_inliers;
  options.orb_chi2_gate = options_.tracking.chi2_threshold;
  options.marker_gate_px = options_.metric.max_marker_rms_px;
  const PoseSupport support = meter.Result(options);
  record->rms_px = support.rms_px;
  record->confidence = support.confidence;
}

KeyFrameId MonocularTracker::MakeKeyFrame(Map* map, const PendingFrame& frame, const Rigid3d& camera_from_world) {
  KeyFrame kf;
  kf.frame = FrameId(frame.frame);
  kf.timestamp_ns = frame.timestamp_ns;
  kf.camera_from_world = camera_from_world;
  const OrbFeatures& f = frame.features;
  kf.keypoints = ToKeyPointObservations(f);
  const KeyFrameId id = map->AddKeyFrame(std::move(kf));
  map->SetFrameAnchor(FrameId(frame.frame), {id, Rigid3d()});
  const int map_index = static_cast<int>(map->id().value());
  place_index_.try_emplace(map_index, options_.place_recognition);
  place_index_.at(map_index).Add(id, f.descriptors);
  return id;
}

const std::vector<MapPointId>& MonocularTracker::LocalPoints(Map& map) {
  LocalPointsCache& cache = local_points_;
  if (cache.points.empty() || cache.map != map.id() || cache.structure_version != map.structure_version() ||
      cache.centre != reference_keyframe_) {
    cache.points = LocalPointsAround(map, reference_keyframe_);
    cache.resolved.clear();
    for (const MapPointId p : cache.points) cache.resolved.push_back(&map.mutable_map_point(p));
    cache.map = map.id();
    cache.structure_version = map.structure_version();
    cache.centre = reference_keyframe_;
  }
  return cache.points;
}

void MonocularTracker::CountVisibility(Map& map, const FrameTrackingResult& tracked) const {
  // Visible points come in candidate order (ascending ids): walk the cached local points
  // alongside while they are still valid, look up the rest.
  const LocalPointsCache& cache = local_points_;
  const bool cached = cache.map == map.id() && cache.structure_version == map.structure_version();
  size_t cursor = 0;
  for (const MapPointId p : tracked.visible) {
    MapPoint* point = nullptr;
    if (cached) {
      while (cursor < cache.points.size() && cache.points[cursor] < p) ++cursor;
      if (cursor < cache.points.size() && cache.points[cursor] == p) point = cache.resolved[cursor];
    }
    if (!point) point = map.FindMutableMapPoint(p);
    if (point) ++point->times_visible;
  }
  for (const auto& [index, p] : tracked.inlier_matches)
    if (MapPoint* point = map.FindMutableMapPoint(p)) ++point->times_found;
}

std::vector<MapPointId> MonocularTracker::LocalPointsAround(const Map& map, KeyFrameId centre) const {
  std::vector<KeyFrameId> local = {centre};
  for (const KeyFrameId k : map.CovisibleKeyFrames(centre)) {
    if (local.size() >= 12) break;
    local.push_back(k);
  }
  // Sorted and unique, as a std::set would give, without a tree node per point every frame.
  std::vector<MapPointId> points;
  for (const KeyFrameId k : local)
    for (const MapPointId p : map.keyframe(k).point_of_keypoint)
      if (p.valid()) points.push_back(p);
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  return points;
}

void MonocularTracker::ProcessFrame(int64_t frame, TimestampNs timestamp_ns, const Image& gray,
                                    const FrameMarkerInput* markers) {
  ProcessPrepared(PrepareFrame(frame, timestamp_ns, gray, markers));
}

PreparedFrame MonocularTracker::PrepareFrame(int64_t frame, TimestampNs timestamp_ns, const Image& gray,
                                             const FrameMarkerInput* markers) const {
  const auto start = std::chrono::steady_clock::now();
  PreparedFrame prepared;
  prepared.frame = frame;
  prepared.timestamp_ns = timestamp_ns;
  std::optional<Image> mask;
  if (markers && !markers->mask_regions.empty())
    mask = MakeExclusionMask(gray.width, gray.height, markers->mask_regions);
  prepared.features = extractor_.Extract(gray, mask ? &*mask : nullptr, &camera_);
  if (markers && options_.metric.enabled) prepared.anchors = markers->anchors;
  prepared.extraction_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return prepared;
}

void MonocularTracker::ProcessPrepared(PreparedFrame prepared) {
  timings_.extraction_s += prepared.extraction_s;
  const int64_t frame = prepared.frame;
  const TimestampNs timestamp_ns = prepared.timestamp_ns;
  const PendingFrame current{frame, timestamp_ns, std::move(prepared.features), std::move(prepared.anchors)};
  TrackedFrame record;
  record.frame = frame;
  record.timestamp_ns = timestamp_ns;
  if (tracking_) {
    Track(current, &record);
  } else {
    StageTimer timer(&timings_.initialization_s);
    TryInitialize(current, &record);
  }
  record.metric_at_capture = record.map >= 0 && atlas_.maps()[record.map]->metric();
  frames_.push_back(record);
}

void MonocularTracker::StartTracking(int map_index, KeyFrameId keyframe, int tracked, const Rigid3d& pose) {
  tracking_ = true;
  current_map_ = map_index;
  reference_keyframe_ = keyframe;
  reference_tracked_ = tracked;
  frames_since_keyframe_ = 0;
  lost_frames_ = 0;
  last_pose_ = pose;
  velocity_ = Rigid3d();
  init_reference_.reset();
  anchor_evidence_since_.reset();
}

bool MonocularTracker::TryMarkerStart(const PendingFrame& current, TrackedFrame* record) {
  // Back into a metric map whose registered anchors are in view, the latest map first.
  for (int m = static_cast<int>(atlas_.maps().size()) - 1; m >= 0; --m) {
    Map& map = *atlas_.maps()[m];
    if (!map.metric()) continue;
    const MarkerPose pose = PoseFromMarkers(camera_, map, current.markers, std::nullopt, options_.metric);
    if (!pose.ok) continue;
    // Link the new keyframe to the ORB points around its nearest keyframe, if they match.
    KeyFrameId nearest;
    double nearest_distance = std::numeric_limits<double>::infinity();
    const Eigen::Vector3d centre = pose.camera_from_world.Inverse().translation;
    for (const auto& [id, kf] : map.keyframes()) {
      const double d = (kf.camera_from_world.Inverse().translation - centre).norm();
      if (d < nearest_distance) nearest_distance = d, nearest = id;
    }
    FrameTrackingResult tracked = TrackFrame(camera_, map, LocalPointsAround(map, nearest), current.features,
                                             pose.camera_from_world, options_.tracking);
    if (!tracked.ok) tracked.inlier_matches.clear();
    tracked.camera_from_world = pose.camera_from_world;
    tracked.inliers = 4 * static_cast<int>(pose.marker_ids.size());
    const KeyFrameId keyframe = MakeKeyFrame(&map, current, pose.camera_from_world);
    map.mutable_keyframe(keyframe).markers = current.markers;
    for (const auto& [index, point] : tracked.inlier_matches) map.AddObservation(keyframe, index, point);
    map.UpdateConnections(keyframe);
    events_.push_back({"relocalization", current.frame, current.timestamp_ns, m,
                       "markers " + std::to_string(pose.marker_ids.size()) + " registered anchor(s), rms " +
                           std::to_string(pose.rms_px) + " px, " + std::to_string(tracked.inlier_matches.size()) +
                           " ORB matches"});
    record->map = m;
    record->reason = "ok";
    record->source = "marker";
    record->inliers = tracked.inliers;
    record->marker_ids = pose.marker_ids;
    record->marker_rms_px = pose.rms_px;
    SetSupport(map, current, {}, pose.camera_from_world, record);
    StartTracking(m, keyframe, tracked.inliers, pose.camera_from_world);
    return true;
  }
  // A strong anchor observation seeds a metric map: the anchor is the world, the camera
  // pose its single-view pose; ORB points join by triangulation once the camera moves.
  const KeyFrameMarker* seed = StrongestSeed(current.markers, options_.metric);
  if (!seed) return false;
  Map& map = atlas_.CreateMap();
  const int map_index = static_cast<int>(atlas_.maps().size()) - 1;
  if (map_index > 0) events_.push_back({"new_map", current.frame, current.timestamp_ns, map_index, "marker-seeded"});
  MarkerLandmark& anchor = map.mutable_marker(seed->id);
  anchor.id = seed->id;
  anchor.side_m = seed->side_m;
  anchor.registered = true;
  map.SetMetric();
  const Rigid3d camera_from_world = seed->camera_from_marker[0];
  const KeyFrameId keyframe = MakeKeyFrame(&map, current, camera_from_world);
  map.mutable_keyframe(keyframe).markers = current.markers;
  events_.push_back({"initialization", current.frame, current.timestamp_ns, map_index,
                     "marker-seeded from marker " + std::to_string(seed->id) + ", rms " + std::to_string(seed->rms_px) +
                         " px, distance " + std::to_string(camera_from_world.translation.norm()) + " m"});
  record->map = map_index;
  record->reason = "ok";
  record->source = "marker";
  record->inliers = 4;
  record->marker_ids = {seed->id};
  record->marker_rms_px = seed->rms_px;
  SetSupport(map, current, {}, camera_from_world, record);
  StartTracking(map_index, keyframe, 4, camera_from_world);
  return true;
}

void MonocularTracker::TryInitialize(const PendingFrame& current, TrackedFrame* record) {
  record->reason = "not_initialized";
  if (!current.markers.empty() && TryMarkerStart(current, record)) return;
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
  const auto keyframe_matches = [&](KeyFrameId k) {
    std::vector<std::pair<int, MapPointId>> observed;
    const std::vector<MapPointId>& points = map.keyframe(k).point_of_keypoint;
    for (size_t i = 0; i < points.size(); ++i)
      if (points[i].valid()) observed.push_back({static_cast<int>(i), points[i]});
    return observed;
  };
  for (TrackedFrame& earlier : frames_) {
    if (earlier.frame != init_reference_->frame) continue;
    earlier.map = map_index;
    earlier.reason = "ok";
    earlier.source = "orb";
    earlier.inliers = two_view.num_points;
    SetSupport(map, *init_reference_, keyframe_matches(k0), map.keyframe(k0).camera_from_world, &earlier);
  }
  record->map = map_index;
  record->reason = "ok";
  record->source = "orb";
  record->inliers = two_view.num_points;
  SetSupport(map, current, keyframe_matches(k1), map.keyframe(k1).camera_from_world, record);
  map.mutable_keyframe(k0).markers = init_reference_->markers;
  map.mutable_keyframe(k1).markers = current.markers;
  StartTracking(map_index, k1, two_view.num_points, map.keyframe(k1).camera_from_world);
  velocity_ = last_pose_ * map.keyframe(k0).camera_from_world.Inverse();
}

FrameTrackingResult MonocularTracker::Relocalize(const Map& map, const PendingFrame& current,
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
FrameTrackingResult MonocularTracker::RelocalizeAgainst(const Map& map, const PendingFrame& current,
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

void MonocularTracker::TrackWithMarkers(const Map& map, const PendingFrame& current,
                                        const std::vector<MapPointId>& local_points, bool seeded,
                                        const Rigid3d& predicted, FrameTrackingResult* tracked, std::string* source,
                                        TrackedFrame* record) {
  const int map_index = current_map_;
  const auto refine_orb_pose = [&]() { return RefineWithAnchors(map, current, tracked, source, record); };
  bool orb_contradicted = false;
  if (tracked->ok) {
    orb_contradicted = !refine_orb_pose();
    const bool anchors_continuous =
        anchors_explained_at_ && NsToSeconds(current.timestamp_ns - *anchors_explained_at_) <=
                                     options_.metric.anchor_override_max_gap_s;
    if (*source == "marker+orb") anchors_explained_at_ = current.timestamp_ns;
    if (!orb_contradicted || !anchors_continuous) return;
  }
  // ORB failed, or the anchors in view disagree with it (at low frame rates and in blur the
  // motion model can lock onto the wrong structure): a pose from the anchors alone, if they
  // agree among themselves, wins.
  const MarkerPose pose = PoseFromMarkers(camera_, map, current.markers,
                                          lost_frames_ == 0 ? std::optional<Rigid3d>(predicted) : std::nullopt,
                                          options_.metric);
  if (!pose.ok) {
    if (!orb_contradicted && tracked->reason.empty()) tracked->reason = "markers_" + pose.reason;
    return;
  }
  if (lost_frames_ > 0)
    events_.push_back({"relocalization", current.frame, current.timestamp_ns, map_index,
                       "markers " + std::to_string(pose.marker_ids.size()) + " registered anchor(s)"});
  *source = "orb";
  record->marker_ids.clear();
  record->marker_rms_px = 0.0;
  // The ORB structure may still match from the marker pose.
  FrameTrackingResult from_markers;
  if (!seeded)
    from_markers = TrackFrame(camera_, map, local_points, current.features, pose.camera_from_world, options_.tracking);
  if (from_markers.ok) {
    *tracked = from_markers;
    if (refine_orb_pose()) {
      if (*source == "marker+orb") anchors_explained_at_ = current.timestamp_ns;
      return;
    }
  }
  anchors_explained_at_ = current.timestamp_ns;
  *tracked = FrameTrackingResult();
  tracked->ok = true;
  tracked->reason = "ok";
  tracked->camera_from_world = pose.camera_from_world;
  tracked->inliers = 4 * static_cast<int>(pose.marker_ids.size());
  *source = "marker";
  record->marker_ids = pose.marker_ids;
  record->marker_rms_px = pose.rms_px;
}

bool MonocularTracker::RefineWithAnchors(const Map& map, const PendingFrame& current, FrameTrackingResult* tracked,
                                         std::string* source, TrackedFrame* record) const {
  const JointPoseResult joint = RefinePoseWithMarkers(camera_, map, current.features, tracked->inlier_matches,
                                                      current.markers, tracked->camera_from_world, options_.metric);
  if (!joint.marker_ids.empty()) {
    tracked->camera_from_world = joint.camera_from_world;
    *source = "marker+orb";
    record->marker_ids = joint.marker_ids;
    record->marker_rms_px = joint.marker_rms_px;
  }
  return joint.conflicting_ids.size() <= joint.marker_ids.size();
}

bool MonocularTracker::TransitionDue(const Map& map, const PendingFrame& current) {
  if (!options_.metric.enabled || map.metric() || !StrongestSeed(current.markers, options_.metric)) {
    anchor_evidence_since_.reset();
    return false;
  }
  if (!anchor_evidence_since_) anchor_evidence_since_ = current.timestamp_ns;
  return NsToSeconds(current.timestamp_ns - *anchor_evidence_since_) >= options_.metric.transition_map_after_s;
}

void MonocularTracker::Track(const PendingFrame& current, TrackedFrame* record) {
  Map& map = *atlas_.maps()[current_map_];
  const int map_index = current_map_;
  if (restart_at_anchor_ && StrongestSeed(current.markers, options_.metric)) {
    restart_at_anchor_ = false;
    tracking_ = false;
    init_reference_.reset();
    if (TryMarkerStart(current, record)) return;
  }
  if (TransitionDue(map, current)) {
    events_.push_back({"transition_map", current.frame, current.timestamp_ns, map_index,
                       "anchors seen for " + std::to_string(options_.metric.transition_map_after_s) +
                           " s without an observable visual scale: a marker-seeded map starts, " +
                           MapName(map_index) + " is kept"});
    tracking_ = false;
    init_reference_.reset();
    if (TryMarkerStart(current, record)) return;
  }
  const std::vector<MapPointId> local_points = LocalPoints(map);
  // A marker-seeded map has no ORB structure yet: markers carry it until points exist.
  const bool seeded = map.metric() && static_cast<int>(local_points.size()) < options_.metric.min_map_points_for_orb;
  const Rigid3d predicted = velocity_ * last_pose_;
  // After lost frames the motion model predicts nothing: only relocalisation may resume.
  FrameTrackingResult tracked;
  std::string source = "orb";
  {
    StageTimer timer(&timings_.tracking_s);
    if (lost_frames_ == 0 && !seeded)
      tracked = TrackFrame(camera_, map, local_points, current.features, predicted, options_.tracking,
                           &local_points_.resolved);
    if (map.metric() && !current.markers.empty())
      TrackWithMarkers(map, current, local_points, seeded, predicted, &tracked, &source, record);
  }
  if (!tracked.ok && !seeded) {
    KeyFrameId keyframe;
    FrameTrackingResult relocalized = Relocalize(map, current, &keyframe);
    // In a metric map the anchors in view must not contradict a relocalised pose.
    if (relocalized.ok && map.metric() && !current.markers.empty() &&
        !RefineWithAnchors(map, current, &relocalized, &source, record)) {
      relocalized.ok = false;
      relocalized.reason = "relocalization_contradicted_by_anchors";
    }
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
    record->reason = "lost_" + (tracked.reason.empty() ? std::string("no_evidence") : tracked.reason);
    record->marker_ids.clear();
    if (++lost_frames_ > options_.max_lost_frames) {
      // A persistent loss: the next initialisation starts a new map.
      events_.push_back({"lost", current.frame, current.timestamp_ns, map_index,
                         std::to_string(lost_frames_) + " frames without tracking"});
      tracking_ = false;
      init_reference_.reset();
    }
    return;
  }
  // How often each point is found where it is predicted: the culling's evidence.
  CountVisibility(map, tracked);
  lost_frames_ = 0;
  velocity_ = tracked.camera_from_world * last_pose_.Inverse();
  last_pose_ = tracked.camera_from_world;
  record->map = map_index;
  record->reason = "ok";
  record->source = source;
  record->inliers = tracked.inliers;
  SetSupport(map, current, tracked.inlier_matches, tracked.camera_from_world, record);
  ++frames_since_keyframe_;
  bool need_keyframe = false;
  if (seeded) {
    // Enough baseline for triangulation against the last keyframe.
    const double distance = MedianMarkerDistance(current.markers);
    const double baseline = (tracked.camera_from_world.Inverse().translation -
                             map.keyframe(reference_keyframe_).camera_from_world.Inverse().translation)
                                .norm();
    need_keyframe = distance > 0 && baseline >= options_.metric.seeded_keyframe_baseline_ratio * distance;
  } else {
    need_keyframe = frames_since_keyframe_ >= options_.keyframe_interval ||
                    tracked.inliers < options_.keyframe_inlier_ratio * reference_tracked_ ||
                    (tracked.inliers < options_.keyframe_min_inliers &&
                     frames_since_keyframe_ >= options_.weak_keyframe_interval);
  }
  bool triangulate = true;
  if (need_keyframe && seeded && static_cast<int>(map.map_points().size()) < options_.metric.min_map_points_for_orb) {
    if (SeedStructure(&map, current, tracked.camera_from_world)) return;
    // No structure yet: after a longer baseline a marker-only keyframe still carries the
    // marker observations (anchor registration, marker BA), and later structure starts there.
    const double distance = MedianMarkerDistance(current.markers);
    const double baseline = (tracked.camera_from_world.Inverse().translation -
                             map.keyframe(reference_keyframe_).camera_from_world.Inverse().translation)
                                .norm();
    need_keyframe = baseline >= options_.metric.marker_keyframe_baseline_ratio * distance;
    triangulate = false;
  }
  if (!need_keyframe) {
    map.SetFrameAnchor(FrameId(current.frame),
                       {reference_keyframe_,
                        tracked.camera_from_world * map.keyframe(reference_keyframe_).camera_from_world.Inverse()});
    return;
  }
  AddKeyFrame(&map, current, tracked, triangulate);
}

void MonocularTracker::AddKeyFrame(Map* map, const PendingFrame& current, const FrameTrackingResult& tracked,
                                   bool triangulate) {
  const KeyFrameId keyframe = MakeKeyFrame(map, current, tracked.camera_from_world);
  map->mutable_keyframe(keyframe).markers = current.markers;
  for (const auto& [index, point] : tracked.inlier_matches)
    if (map->HasMapPoint(point) && !map->map_point(point).observations.count(keyframe))
      map->AddObservation(keyframe, index, point);
  map->UpdateConnections(keyframe);
  std::vector<KeyFrameId> neighbours = map->CovisibleKeyFrames(keyframe);
  if (static_cast<int>(neighbours.size()) > options_.triangulation_neighbours)
    neighbours.resize(options_.triangulation_neighbours);
  {
    // The previous keyframes see the newest part of the scene (after a fast turn they are
    // not the most covisible ones), and are the only partners before covisibility exists.
    auto it = map->keyframes().find(keyframe);
    for (int n = 0; n < 3 && it != map->keyframes().begin(); ++n) {
      --it;
      if (std::find(neighbours.begin(), neighbours.end(), it->first) == neighbours.end()) neighbours.push_back(it->first);
    }
  }
  int culled = 0;
  if (options_.cull_points) {
    StageTimer timer(&timings_.triangulation_s);
    culled = CullRecentMapPoints(map, keyframe, options_.point_culling);
  }
  int created = 0;
  if (triangulate) {
    StageTimer timer(&timings_.triangulation_s);
    created = TriangulateNewPoints(camera_, map, keyframe, neighbours, options_.triangulation);
  }
  int fused = 0;
  if (options_.fuse_points) {
    StageTimer timer(&timings_.triangulation_s);
    fused = FuseNewPoints(camera_, map, keyframe, options_.point_fusion).merged;
  }
  {
    StageTimer timer(&timings_.local_bundle_s);
    LocalBundleAdjustment(camera_, map, keyframe, options_.local_bundle);
  }
  int culled_keyframes = 0;
  if (options_.cull_keyframes) {
    StageTimer timer(&timings_.local_bundle_s);
    KeyFrameIndex& index = place_index_.at(current_map_);
    culled_keyframes = CullRedundantKeyFrames(map, keyframe, {reference_keyframe_}, options_.keyframe_culling,
                                              [&](const KeyFrame& victim) {
                                                index.Remove(victim.id, KeyPointDescriptors(victim));
                                              });
  }
  events_.push_back({"keyframe", current.frame, current.timestamp_ns, current_map_,
                     std::to_string(tracked.inliers) + " tracked, " + std::to_string(created) + " new points, " +
                         (options_.fuse_points ? std::to_string(fused) + " fused, " : std::string()) +
                         std::to_string(culled) + " points culled, " + std::to_string(culled_keyframes) +
                         " redundant keyframes culled"});
  {
    StageTimer timer(&timings_.metric_s);
    UpdateMetricState(map, current);
  }
  {
    StageTimer timer(&timings_.loop_closure_s);
    TryLoopClosure(map, keyframe, current);
  }
  last_pose_ = map->keyframe(keyframe).camera_from_world;
  reference_keyframe_ = keyframe;
  reference_tracked_ = tracked.inliers;
  frames_since_keyframe_ = 0;
  if (options_.merge_maps) {
    StageTimer timer(&timings_.loop_closure_s);
    const int before = current_map_;
    if (options_.merge_by_place) TryMapMerge(keyframe, current);
    if (current_map_ == before && atlas_.maps()[current_map_]->HasKeyFrame(keyframe)) TryAnchorMerge(keyframe, current);
  }
}

void MonocularTracker::TryMapMerge(KeyFrameId keyframe, const PendingFrame& current) {
  Map& map = *atlas_.maps()[current_map_];
  const int current_index = current_map_;
  // A map whose scale a closure contradicted takes part in no merge: its keyframe ids mark
  // the contradicted stretch, and merged keyframes would land in it.
  if (map.scale_contradicted()) return;
  for (int other_index = static_cast<int>(atlas_.maps().size()) - 1; other_index >= 0; --other_index) {
    Map& other = *atlas_.maps()[other_index];
    if (other_index == current_index || other.empty() || other.scale_contradicted() || !place_index_.count(other_index))
      continue;
    const auto candidates = PlaceCandidates(map, keyframe, place_index_.at(current_index),
                                            place_index_.at(other_index), {}, options_.loop,
                                            static_cast<size_t>(options_.loop.max_candidates));
    for (const auto& [candidate, votes] : candidates) {
      const bool rigid = map.metric() && other.metric();
      const LoopResult place = VerifyPlace(camera_, map, keyframe, other, candidate, !rigid, options_.loop);
      const std::string evidence = "keyframe " + std::to_string(keyframe.value()) + " with " +
                                   MapName(other_index) + " keyframe " + std::to_string(candidate.value()) + ": " +
                                   std::to_string(votes) + " score, " + std::to_string(place.matches) + " matches, " +
                                   std::to_string(place.inliers) + " inliers, " +
                                   std::to_string(place.projection_matches) + " projected";
      if (!place.accepted) {
        // Only candidates that reached the geometric check are worth a record.
        if (place.matches >= options_.loop.min_matches)
          events_.push_back({"merge_rejected", current.frame, current.timestamp_ns, current_index,
                             evidence + "; " + place.reason});
        continue;
      }
      const double disagreement =
          CommonAnchorDisagreement(map, other, CurrentWorldFromOtherWorld(map, keyframe, other, place));
      if (disagreement > options_.merge_max_anchor_disagreement_m) {
        events_.push_back({"merge_rejected", current.frame, current.timestamp_ns, current_index,
                           evidence + "; a common anchor disagrees by " + std::to_string(disagreement) + " m"});
        continue;
      }
      const bool current_survives = CurrentMapSurvives(map, current_index, other, other_index);
      AdoptMerge(current_index, other_index, MergeMaps(&map, keyframe, &other, place, current_survives), evidence,
                 current);
      return;
    }
  }
}

void MonocularTracker::TryAnchorMerge(KeyFrameId keyframe, const PendingFrame& current) {
  Map& map = *atlas_.maps()[current_map_];
  const int current_index = current_map_;
  if (!map.metric() || map.scale_contradicted()) return;  // see TryMapMerge
  for (int other_index = 0; other_index < static_cast<int>(atlas_.maps().size()); ++other_index) {
    Map& other = *atlas_.maps()[other_index];
    if (other_index == current_index || other.empty() || !other.metric() || other.scale_contradicted()) continue;
    const int marker = CommonAnchorForMerge(camera_, map, other, options_.anchor_merge);
    if (marker < 0) continue;
    const double disagreement =
        CommonAnchorDisagreement(map, other, CurrentWorldFromOtherWorldThroughAnchor(map, other, marker));
    const std::string evidence = "common anchor " + std::to_string(marker) + " with " + MapName(other_index);
    if (disagreement > options_.merge_max_anchor_disagreement_m) {
      events_.push_back({"merge_rejected", current.frame, current.timestamp_ns, current_index,
                         evidence + "; another common anchor disagrees by " + std::to_string(disagreement) + " m"});
      continue;
    }
    const bool current_survives = CurrentMapSurvives(map, current_index, other, other_index);
    AdoptMerge(current_index, other_index, MergeMapsThroughAnchor(&map, keyframe, &other, marker, current_survives),
               evidence, current);
    return;
  }
}

void MonocularTracker::AdoptMerge(int current_index, int other_index, const MapMergeResult& merge,
                                  const std::string& evidence, const PendingFrame& current) {
  const int survivor = merge.current_survives ? current_index : other_index;
  const int absorbed = merge.current_survives ? other_index : current_index;
  Map& merged = *atlas_.maps()[survivor];
  GlobalBundleAdjustment(camera_, &merged, options_.local_bundle);
  // The absorbed map's keyframes are found again under their new ids.
  KeyFrameIndex& index = place_index_.at(survivor);
  for (const auto& [old_id, new_id] : merge.ids.keyframes) index.Add(new_id, KeyPointDescriptors(merged.keyframe(new_id)));
  place_index_.erase(absorbed);
  // Both maps' candidate chains name keyframes by ids the merge renumbered or joined.
  loop_consistency_.erase(absorbed);
  loop_consistency_.erase(survivor);
  for (TrackedFrame& f : frames_)
    if (f.map == absorbed) f.map = survivor;
  current_map_ = survivor;
  reference_keyframe_ = merge.current_keyframe;
  last_pose_ = merged.keyframe(merge.current_keyframe).camera_from_world;
  if (!merge.current_survives) velocity_.translation *= merge.scale;
  events_.push_back({"map_merge", current.frame, current.timestamp_ns, survivor,
                     MapName(absorbed) + " into " + MapName(survivor) + " (" + evidence + "), scale " +
                         std::to_string(merge.scale) + ", " + std::to_string(merge.fused) + " points fused, " +
                         std::to_string(merge.ids.keyframes.size()) + " keyframes moved"});
}

bool MonocularTracker::SeedStructure(Map* map, const PendingFrame& current, const Rigid3d& camera_from_world) {
  const KeyFrameId reference = reference_keyframe_;
  const Rigid3d reference_from_world = map->keyframe(reference).camera_from_world;
  const std::vector<OrbDescriptor> descriptors = KeyPointDescriptors(map->keyframe(reference));
  const auto matches = MatchBruteForce(descriptors, current.features.descriptors);
  if (static_cast<int>(matches.size()) < options_.min_initialization_matches) return false;
  std::vector<Eigen::Vector2d> first, second;
  for (const auto& m : matches) {
    first.push_back(map->keyframe(reference).keypoints[m.first].pixel);
    second.push_back(current.features.keypoints[m.second].pixel);
  }
  const TwoViewResult two_view = InitializeTwoView(camera_, first, second, options_.initialization);
  if (!two_view.success) return false;
  // The images and the markers must tell the same relative motion: a planar scene can give a
  // wrong homography decomposition that no later optimisation undoes.
  const Rigid3d marker_motion = camera_from_world * reference_from_world.Inverse();
  const double rotation_deg = marker_motion.rotation.angularDistance(two_view.second_from_first.rotation) * 180.0 / M_PI;
  const double direction_deg =
      std::acos(std::clamp(marker_motion.translation.normalized().dot(two_view.second_from_first.translation.normalized()),
                           -1.0, 1.0)) *
      180.0 / M_PI;
  if (rotation_deg > options_.metric.seed_max_rotation_disagreement_deg ||
      direction_deg > options_.metric.seed_max_direction_disagreement_deg) {
    events_.push_back({"structure_rejected", current.frame, current.timestamp_ns, current_map_,
                       two_view.model + " disagrees with the markers: rotation " + std::to_string(rotation_deg) +
                           " deg, translation direction " + std::to_string(direction_deg) + " deg"});
    return false;
  }
  const double baseline =
      (camera_from_world.Inverse().translation - reference_from_world.Inverse().translation).norm();
  const double scale = baseline / two_view.second_from_first.translation.norm();
  Rigid3d second_from_first = two_view.second_from_first;
  second_from_first.translation *= scale;
  const KeyFrameId keyframe = MakeKeyFrame(map, current, second_from_first * reference_from_world);
  map->mutable_keyframe(keyframe).markers = current.markers;
  const Rigid3d world_from_reference = reference_from_world.Inverse();
  int created = 0;
  for (size_t i = 0; i < matches.size(); ++i) {
    if (!two_view.triangulated[i] || map->keyframe(reference).point_of_keypoint[matches[i].first].valid()) continue;
    const MapPointId p =
        map->AddMapPoint(world_from_reference * (scale * two_view.points[i]), descriptors[matches[i].first], reference);
    map->AddObservation(reference, matches[i].first, p);
    map->AddObservation(keyframe, matches[i].second, p);
    ++created;
  }
  map->UpdateConnections(reference);
  map->UpdateConnections(keyframe);
  LocalBundleAdjustment(camera_, map, keyframe, options_.local_bundle);
  events_.push_back({"keyframe", current.frame, current.timestamp_ns, current_map_,
                     "two-view structure (" + two_view.model + ", parallax " + std::to_string(two_view.parallax_deg) +
                         " deg): " + std::to_string(created) + " points at the marker baseline " +
                         std::to_string(baseline) + " m"});
  UpdateMetricState(map, current);
  last_pose_ = map->keyframe(keyframe).camera_from_world;
  reference_keyframe_ = keyframe;
  reference_tracked_ = created;
  frames_since_keyframe_ = 0;
  return true;
}

bool MonocularTracker::TryMarkerLoopClosure(Map* map, KeyFrameId keyframe, const PendingFrame& current) {
  if (!options_.loop.markers || !map->metric()) return false;
  const KeyFrame& kf = map->keyframe(keyframe);
  // The oldest earlier keyframe that saw one of this keyframe's registered anchors, if no
  // keyframe that saw it shares points with this one and none of the last min_keyframe_gap
  // keyframes saw it (a revisit, not continuous sight).
  const std::vector<KeyFrameId> covisible = map->CovisibleKeyFrames(keyframe);
  std::optional<KeyFrameId> loop_keyframe;
  int anchor = -1;
  for (const KeyFrameMarker& m : kf.markers) {
    const auto it = map->markers().find(m.id);
    if (it == map->markers().end() || !it->second.registered || m.weight < 1.0) continue;
    std::optional<KeyFrameId> oldest;
    bool seen_nearby = false;
    for (const auto& [id, other] : map->keyframes()) {
      if (id == keyframe) continue;
      if (std::none_of(other.markers.begin(), other.markers.end(), [&](const KeyFrameMarker& o) { return o.id == m.id; }))
        continue;
      seen_nearby = seen_nearby || std::find(covisible.begin(), covisible.end(), id) != covisible.end() ||
                    static_cast<int64_t>(keyframe.value()) - static_cast<int64_t>(id.value()) <
                        options_.loop.min_keyframe_gap;
      if (!oldest) oldest = id;
    }
    if (oldest && !seen_nearby && (!loop_keyframe || *oldest < *loop_keyframe)) {
      loop_keyframe = oldest;
      anchor = m.id;
    }
  }
  if (!loop_keyframe) return false;
  const MarkerPose pose = PoseFromMarkers(camera_, *map, kf.markers, std::nullopt, options_.metric);
  const std::string evidence = "keyframe " + std::to_string(keyframe.value()) + " sees anchor " +
                               std::to_string(anchor) + " again (first seen by keyframe " +
                               std::to_string(loop_keyframe->value()) + ")";
  if (!pose.ok) {
    events_.push_back({"marker_loop_rejected", current.frame, current.timestamp_ns, current_map_,
                       evidence + "; the anchors give no pose: " + pose.reason});
    return false;
  }
  const double miss =
      (pose.camera_from_world.Inverse().translation - kf.camera_from_world.Inverse().translation).norm();
  if (miss < options_.loop.marker_min_correction_m) return false;  // nothing to correct
  LoopResult loop;
  loop.accepted = true;
  loop.keyframe = keyframe;
  loop.loop_keyframe = *loop_keyframe;
  loop.current_from_loop = Sim3d(pose.camera_from_world * map->keyframe(*loop_keyframe).camera_from_world.Inverse());
  const LoopCorrection correction = CloseLoop(map, loop, options_.loop);
  GlobalBundleAdjustment(camera_, map, options_.local_bundle);
  events_.push_back({"marker_loop_accepted", current.frame, current.timestamp_ns, current_map_,
                     evidence + ": the ORB pose missed the anchors' by " + std::to_string(miss) + " m (" +
                         std::to_string(pose.marker_ids.size()) + " anchors, " + std::to_string(pose.rms_px) +
                         " px); window " + std::to_string(correction.window) + " keyframes, " +
                         std::to_string(correction.edges) + " graph edges"});
  return true;
}

void MonocularTracker::TryLoopClosure(Map* map, KeyFrameId keyframe, const PendingFrame& current) {
  if (TryMarkerLoopClosure(map, keyframe, current)) return;
  if (!options_.loop.enabled) return;
  const int map_index = static_cast<int>(map->id().value());
  const LoopResult loop =
      DetectLoop(camera_, *map, keyframe, place_index_.at(map_index), options_.loop, &loop_consistency_[map_index]);
  const std::string evidence = "keyframe " + std::to_string(keyframe.value()) + " with " +
                               std::to_string(loop.loop_keyframe.value()) + ": " + std::to_string(loop.votes) +
                               " score, " + std::to_string(loop.matches) + " matches, " +
                               std::to_string(loop.inliers) + " inliers, " + std::to_string(loop.projection_matches) +
                               " projected";
  // Candidates that reached geometric verification are recorded; empty queries are not.
  if (loop.reason == "no_candidate") return;
  events_.push_back({"loop_detected", current.frame, current.timestamp_ns, map_index, evidence});
  if (!loop.accepted) {
    events_.push_back({"loop_rejected", current.frame, current.timestamp_ns, map_index, loop.reason});
    return;
  }
  const LoopCorrection correction = CloseLoop(map, loop, options_.loop);
  GlobalBundleAdjustment(camera_, map, options_.local_bundle);
  velocity_.translation /= correction.scale;
  events_.push_back({"loop_accepted", current.frame, current.timestamp_ns, map_index,
                     evidence + "; window " + std::to_string(correction.window) + " keyframes, " +
                         std::to_string(correction.fused) + " points fused, scale " +
                         std::to_string(correction.scale) + ", moved " + std::to_string(correction.translation_m) +
                         ", " + std::to_string(correction.edges) + " graph edges"});
}

void MonocularTracker::UpdateMetricState(Map* map, const PendingFrame& current) {
  if (!options_.metric.enabled) return;
  if (!map->metric()) {
    const MetricisationResult result = TryMetricise(camera_, map, options_.metric);
    if (result.committed) {
      velocity_.translation *= result.scale;  // the motion model lives in map units
      events_.push_back({"metricisation", current.frame, current.timestamp_ns, current_map_,
                         "anchor " + std::to_string(result.marker) + ", " + std::to_string(result.keyframes) +
                             " keyframes, " + std::to_string(result.observations) + " observations, translation " +
                             std::to_string(result.translation_m) + " m, scale " + std::to_string(result.scale) +
                             ", residual " + std::to_string(result.residual_m) + " m"});
      GlobalBundleAdjustment(camera_, map, options_.local_bundle);
    } else if (result.reason != last_metricisation_reason_ && result.reason != "too_few_marker_observations") {
      events_.push_back({"metricisation_rejected", current.frame, current.timestamp_ns, current_map_, result.reason});
    }
    last_metricisation_reason_ = result.reason;
    if (!map->metric()) return;
  }
  const IntervalClosureResult closure = TryIntervalClosure(camera_, map, options_.metric, options_.local_bundle);
  if (closure.evaluated) {
    const std::string detail = IntervalClosureDetail(closure);
    if (!closure.attempted) {
      events_.push_back({"interval_closure", current.frame, current.timestamp_ns, current_map_, detail});
    } else if (closure.committed) {
      events_.push_back({"re_anchoring", current.frame, current.timestamp_ns, current_map_, detail});
      velocity_.translation *= closure.scale;
    } else {
      events_.push_back({"re_anchoring_rolled_back", current.frame, current.timestamp_ns, current_map_, detail});
    }
    if (closure.scale_contradicted) {
      // No correction may repair it: the stretch loses its metric claim, and B starts a
      // marker-seeded map at its next strong view.
      map->SetScaleContradictedFrom(closure.contradicted_from);
      restart_at_anchor_ = true;
      events_.push_back({"scale_contradicted", current.frame, current.timestamp_ns, current_map_,
                         "anchor " + std::to_string(closure.marker) + " measures the map's scale at " +
                             std::to_string(closure.scale) + ": frames from keyframe " +
                             std::to_string(closure.contradicted_from.value()) +
                             " on are not metric; a marker-seeded map starts"});
    }
  }
  std::vector<std::string> details = closure.registrations;
  RegisterAnchors(camera_, map, options_.metric, &details);
  for (const std::string& detail : details)
    events_.push_back({"anchor_registration", current.frame, current.timestamp_ns, current_map_, detail});
}

void MonocularTracker::Finish() {
  if (options_.final_bundle_iterations <= 0) return;
  StageTimer timer(&timings_.final_bundle_s);
  LocalBundleOptions options = options_.local_bundle;
  options.bundle.max_iterations = options_.final_bundle_iterations;
  for (const auto& map : atlas_.maps()) {
    if (map->keyframes().size() < 2) continue;
    const LocalBundleResult result = GlobalBundleAdjustment(camera_, map.get(), options);
    events_.push_back({"final_optimization", frames_.empty() ? -1 : frames_.back().frame,
                       frames_.empty() ? 0 : frames_.back().timestamp_ns, static_cast<int>(map->id().value()),
                       std::to_string(result.free_keyframes) + " keyframes, " + std::to_string(result.points) +
                           " points, " + std::to_string(result.markers) + " markers"});
  }
}

std::optional<Rigid3d> MonocularTracker::CameraFromWorld(const TrackedFrame& frame) const {
  if (frame.map < 0) return std::nullopt;
  return atlas_.maps()[frame.map]->FrameCameraFromWorld(FrameId(frame.frame));
}

}  // namespace monotag
