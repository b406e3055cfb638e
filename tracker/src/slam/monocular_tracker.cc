#include "monotag/tracker/monocular_tracker.h"

#include <algorithm>
#include <set>

#include "slam/frame_refinement.h"
#include "slam/pose_support.h"
#include "slam/tracker_parts.h"

namespace monotag {

MonocularTracker::MonocularTracker(const Camera& camera, const MonocularTrackerOptions& options)
    : camera_(camera), options_(options), extractor_(options.orb) {
  // A wide image's keypoints start at a higher octave: predictions never go below it.
  options_.tracking.min_octave = options_.orb.FirstLevelFor(camera_.width());
  options_.point_fusion.min_octave = options_.tracking.min_octave;
}

MonocularTracker::MonocularTracker(const Camera& camera, const MonocularTrackerOptions& options, Atlas loaded,
                                   std::string description)
    : MonocularTracker(camera, options) {
  atlas_ = std::move(loaded);
  loaded_maps_ = static_cast<int>(atlas_.maps().size());
  // Their frame indices count another recording's frames: no pass may take them for near
  // in time to this one's.
  for (const auto& map : atlas_.maps())
    for (const auto& [id, kf] : map->keyframes()) map->mutable_keyframe(id).frame = FrameId();
  loaded_description_ = std::move(description);
  for (const auto& map : atlas_.maps()) {
    const int map_index = static_cast<int>(map->id().value());
    KeyFrameIndex& index = place_index_.try_emplace(map_index, options_.place_recognition).first->second;
    for (const auto& [id, kf] : map->keyframes()) index.Add(id, KeyPointDescriptors(kf));
  }
}

MonocularTracker::~MonocularTracker() = default;

FrameMarkerInput MakeFrameMarkerInput(const std::vector<AdmittedMarker>& static_markers,
                                      std::vector<std::array<Eigen::Vector2d, 4>> quads, const MetricOptions& options) {
  return {StaticMarkerEvidence(static_markers, options), std::move(quads)};
}

void MonocularTracker::SetSupport(const Map& map, const PreparedFrame& frame,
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
  const PoseSupport support = meter.Result(TrackerSupportOptions(options_));
  record->rms_px = support.rms_px;
  record->confidence = support.confidence;
  record->pose_keypoints_px.clear();
  const size_t step = matches.size() / TrackedFrame::kMaxPoseKeypoints + 1;
  for (size_t i = 0; i < matches.size(); i += step)
    record->pose_keypoints_px.push_back(frame.features.keypoints[matches[i].first].pixel.cast<float>());
}

KeyFrameId MonocularTracker::MakeKeyFrame(Map* map, const PreparedFrame& frame, const Rigid3d& camera_from_world) {
  KeyFrame kf;
  kf.frame = FrameId(frame.frame);
  kf.timestamp_ns = frame.timestamp_ns;
  kf.camera_from_world = camera_from_world;
  last_keyframe_ns_ = frame.timestamp_ns;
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

PreparedFrame MonocularTracker::PrepareFrame(int64_t frame, TimestampNs timestamp_ns, const Image& gray,
                                             const FrameMarkerInput* markers) const {
  const Stopwatch watch;
  PreparedFrame prepared;
  prepared.frame = frame;
  prepared.timestamp_ns = timestamp_ns;
  std::optional<Image> mask;
  if (markers && !markers->mask_regions.empty())
    mask = MakeExclusionMask(gray.width, gray.height, markers->mask_regions);
  prepared.features = extractor_.Extract(gray, mask ? &*mask : nullptr, &camera_);
  if (markers && options_.metric.enabled) prepared.markers = markers->anchors;
  prepared.extraction_s = watch.Seconds();
  return prepared;
}

void MonocularTracker::ProcessPrepared(PreparedFrame prepared) {
  timings_.extraction_s += prepared.extraction_s;
  const PreparedFrame current = std::move(prepared);
  if (frames_.empty() && loaded_maps_ > 0) Emit(EventType::kAtlasLoaded, current, -1, loaded_description_);
  TrackedFrame record;
  record.frame = current.frame;
  record.timestamp_ns = current.timestamp_ns;
  // What the anchor-consistency check of the published pose measures (publication.h).
  for (const KeyFrameMarker& m : current.markers)
    if (m.accepted) record.anchors_in_view.push_back({m.id, m.corners_px});
  if (tracking_) {
    Track(current, &record);
  } else {
    ScopedTimer timer(&timings_.initialization_s);
    TryInitialize(current, &record);
  }
  // A merge at this frame's keyframe moved its map into the survivor (frames already kept
  // were renamed by the merge; this one is kept only now).
  if (record.map >= 0 && atlas_.maps()[record.map]->empty()) record.map = current_map_;
  record.metric_at_capture = record.map >= 0 && atlas_.maps()[record.map]->metric();
  if (!record.metric_at_capture) record.markers_without_metric_pose = current.markers;
  frames_.push_back(record);
  HoldForRecovery(current, frames_.back());
}

void MonocularTracker::Emit(EventType type, const PreparedFrame& at, int map_index, std::string detail) {
  Emit(type, at.frame, at.timestamp_ns, map_index, std::move(detail));
}

void MonocularTracker::Emit(EventType type, int64_t frame, TimestampNs timestamp_ns, int map_index,
                            std::string detail) {
                            events_.push_back({type, frame, timestamp_ns, map_index < 0 ? std::string() : MapName(map_index), std::move(detail)});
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

void MonocularTracker::Track(const PreparedFrame& current, TrackedFrame* record) {
  Map& map = *atlas_.maps()[current_map_];
  const int map_index = current_map_;
  if (restart_at_anchor_ && StrongestSeed(current.markers, options_.metric)) {
    restart_at_anchor_ = false;
    tracking_ = false;
    init_reference_.reset();
    if (TryMarkerStart(current, record)) return;
  }
  if (TransitionDue(map, current)) {
    Emit(EventType::kTransitionMap, current, map_index,
         "anchors seen for " + std::to_string(options_.metric.transition_map_after_s) +
         " s without an observable visual scale: a marker-seeded map starts, " +
         MapName(map_index) + " is kept");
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
    ScopedTimer timer(&timings_.tracking_s);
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
      Emit(EventType::kRelocalization, current, map_index,
           std::to_string(relocalized.inliers) + " inliers against keyframe " +
           std::to_string(keyframe.value()));
      reference_keyframe_ = keyframe;
      // When the previous frame had a pose the motion since then is measured below (a fast
      // turn the motion model missed); across a gap there is none.
      if (lost_frames_ > 0) last_pose_ = relocalized.camera_from_world;
      tracked = relocalized;
    } else if (tracked.reason.empty()) {
      tracked.reason = relocalized.reason;
    }
  }
  if (!tracked.ok && !seeded && ResumeInAnotherMap(current, record)) return;
  if (!tracked.ok) {
    record->reason = "lost_" + (tracked.reason.empty() ? std::string("no_evidence") : tracked.reason);
    record->marker_ids.clear();
    if (++lost_frames_ > options_.max_lost_frames) {
      // A persistent loss: the next initialisation starts a new map.
      Emit(EventType::kLost, current, map_index,
           std::to_string(lost_frames_) + " frames without tracking");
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
    const bool revisit = options_.keyframe_revisit_share < 1.0 &&
                         RevisitShare(map, tracked, current.timestamp_ns, options_.keyframe_revisit_age_s) >
                             options_.keyframe_revisit_share;
    if (revisit) {
      const KeyFrameId leading = MostSharedKeyFrame(map, tracked).first;
      if (leading.valid()) reference_keyframe_ = leading;
    }
    // The schedule counts frames and time: at a high frame rate frames come too close.
    const double since_s = NsToSeconds(current.timestamp_ns - last_keyframe_ns_);
    const bool scheduled = frames_since_keyframe_ >= options_.keyframe_interval &&
                           since_s >= (revisit ? std::max(options_.keyframe_revisit_interval_s, options_.keyframe_min_interval_s)
                                               : options_.keyframe_min_interval_s);
    need_keyframe = scheduled ||
                    tracked.inliers < options_.keyframe_inlier_ratio * reference_tracked_ ||
                    (tracked.inliers < options_.keyframe_min_inliers &&
                     frames_since_keyframe_ >= options_.weak_keyframe_interval &&
                     since_s >= options_.weak_keyframe_min_interval_s);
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
    if (options_.refine_frames && !tracked.inlier_matches.empty()) {
      int anchors_visible = 0;
      for (const KeyFrameMarker& m : current.markers) {
        const auto it = map.markers().find(m.id);
        anchors_visible += it != map.markers().end() && it->second.registered;
      }
      // The record is kept once this returns: its index is the next one.
      KeepFrameEvidence(frames_.size(), CaptureFrameEvidence(map.id(), current.features, tracked.inlier_matches,
                                                             current.markers, record->marker_ids, anchors_visible));
    }
    return;
  }
  AddKeyFrame(&map, current, tracked, triangulate);
}

void MonocularTracker::AddKeyFrame(Map* map, const PreparedFrame& current, const FrameTrackingResult& tracked,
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
    ScopedTimer timer(&timings_.triangulation_s);
    culled = CullRecentMapPoints(map, keyframe, options_.point_culling);
  }
  int created = 0;
  if (triangulate) {
    ScopedTimer timer(&timings_.triangulation_s);
    created = TriangulateNewPoints(camera_, map, keyframe, neighbours, options_.triangulation);
  }
  int fused = 0;
  if (options_.fuse_points) {
    ScopedTimer timer(&timings_.triangulation_s);
    fused = FuseNewPoints(camera_, map, keyframe, options_.point_fusion).merged;
  }
  {
    ScopedTimer timer(&timings_.local_bundle_s);
    LocalBundleAdjustment(camera_, map, keyframe, options_.local_bundle);
  }
  int culled_keyframes = 0;
  if (options_.cull_keyframes) {
    ScopedTimer timer(&timings_.local_bundle_s);
    KeyFrameIndex& index = place_index_.at(current_map_);
    culled_keyframes = CullRedundantKeyFrames(map, keyframe, {reference_keyframe_}, options_.keyframe_culling,
                                              [&](const KeyFrame& victim) {
                                                index.Remove(victim.id, KeyPointDescriptors(victim));
                                              });
  }
  Emit(EventType::kKeyFrame, current, current_map_,
       std::to_string(tracked.inliers) + " tracked, " + std::to_string(created) + " new points, " +
       (options_.fuse_points ? std::to_string(fused) + " fused, " : std::string()) +
       std::to_string(culled) + " points culled, " + std::to_string(culled_keyframes) +
       " redundant keyframes culled");
  {
    ScopedTimer timer(&timings_.metric_s);
    UpdateMetricState(map, current);
  }
  {
    ScopedTimer timer(&timings_.loop_closure_s);
    TryLoopClosure(map, keyframe, current);
  }
  last_pose_ = map->keyframe(keyframe).camera_from_world;
  reference_keyframe_ = keyframe;
  reference_tracked_ = tracked.inliers;
  frames_since_keyframe_ = 0;
  if (options_.merge_maps) {
    ScopedTimer timer(&timings_.loop_closure_s);
    const int before = current_map_;
    if (options_.merge_by_place) TryMapMerge(keyframe, current);
    if (current_map_ == before && atlas_.maps()[current_map_]->HasKeyFrame(keyframe)) TryAnchorMerge(keyframe, current);
  }
}

void MonocularTracker::Finish() {
  LocalBundleOptions options = options_.local_bundle;
  options.bundle.max_iterations = options_.final_bundle_iterations;
  for (const auto& map : atlas_.maps()) {
    if (options_.final_bundle_iterations <= 0 || map->keyframes().size() < 2) continue;
    const LocalBundleResult result = GlobalBundleAdjustment(camera_, map.get(), options);
    Emit(EventType::kFinalOptimization, frames_.empty() ? -1 : frames_.back().frame,
         frames_.empty() ? 0 : frames_.back().timestamp_ns, static_cast<int>(map->id().value()),
         std::to_string(result.free_keyframes) + " keyframes, " + std::to_string(result.points) +
         " points, " + std::to_string(result.markers) + " markers");
  }
  RefineTrackedFrames();
  RecoverFromAnchors();
  RecoverFromMap();
}

std::optional<Rigid3d> MonocularTracker::CameraFromWorld(const TrackedFrame& frame) const {
  if (frame.map < 0) return std::nullopt;
  return atlas_.maps()[frame.map]->FrameCameraFromWorld(FrameId(frame.frame));
}

}  // namespace monotag
