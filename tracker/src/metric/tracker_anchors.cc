// The metric-anchor layer of the tracker: poses refined with (or taken from) the registered
// anchors in view, the transition-map rule, and the map's metric state at keyframes
// (metricisation, interval closures, anchor registration).

#include "monotag/tracker/monocular_tracker.h"

#include <cstdio>
#include <set>

#include "metric/interval_closure.h"
#include "monotag/core/logging.h"
#include "slam/tracker_parts.h"

#include <spdlog/spdlog.h>

namespace monotag {

void MonocularTracker::TrackWithMarkers(const Map& map, const PreparedFrame& current,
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
    Emit(EventType::kRelocalization, current, map_index,
         "markers " + std::to_string(pose.marker_ids.size()) + " registered anchor(s)");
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

bool MonocularTracker::RefineWithAnchors(const Map& map, const PreparedFrame& current, FrameTrackingResult* tracked,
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

bool MonocularTracker::TransitionDue(const Map& map, const PreparedFrame& current) {
  if (!options_.metric.enabled || map.metric() || !StrongestSeed(current.markers, options_.metric)) {
    anchor_evidence_since_.reset();
    return false;
  }
  if (!anchor_evidence_since_) anchor_evidence_since_ = current.timestamp_ns;
  return NsToSeconds(current.timestamp_ns - *anchor_evidence_since_) >= options_.metric.transition_map_after_s;
}

void MonocularTracker::UpdateMetricState(Map* map, const PreparedFrame& current) {
  if (!options_.metric.enabled) return;
  if (!map->metric()) {
    const MetricisationResult result = TryMetricise(camera_, map, options_.metric);
    if (result.committed) {
      velocity_.translation *= result.scale;  // the motion model lives in map units
      Emit(EventType::kMetricisation, current, current_map_,
           "anchor " + std::to_string(result.marker) + ", " + std::to_string(result.keyframes) +
           " keyframes, " + std::to_string(result.observations) + " observations, translation " +
           std::to_string(result.translation_m) + " m, scale " + std::to_string(result.scale) +
           ", residual " + std::to_string(result.residual_m) + " m");
      GlobalBundleAdjustment(camera_, map, options_.local_bundle);
    } else if (result.reason != last_metricisation_reason_ && result.reason != "too_few_marker_observations") {
      Emit(EventType::kMetricisationRejected, current, current_map_, result.reason);
    }
    last_metricisation_reason_ = result.reason;
    if (!map->metric()) return;
  }
  const IntervalClosureResult closure = TryIntervalClosure(camera_, map, options_.metric, options_.local_bundle);
  if (closure.evaluated) {
    const std::string detail = IntervalClosureDetail(closure);
    if (!closure.attempted) {
      Emit(EventType::kIntervalClosure, current, current_map_, detail);
    } else if (closure.committed) {
      Emit(EventType::kReAnchoring, current, current_map_, detail);
      velocity_.translation *= closure.scale;
    } else {
      Emit(EventType::kReAnchoringRolledBack, current, current_map_, detail);
    }
    if (closure.scale_contradicted) {
      // No correction may repair it: the stretch loses its metric claim, and B starts a
      // marker-seeded map at its next strong view.
      map->SetScaleContradictedFrom(closure.contradicted_from);
      restart_at_anchor_ = true;
      Emit(EventType::kScaleContradicted, current, current_map_,
           "anchor " + std::to_string(closure.marker) + " measures the map's scale at " +
           std::to_string(closure.scale) + ": frames from keyframe " +
           std::to_string(closure.contradicted_from.value()) +
           " on are not metric; a marker-seeded map starts");
    }
  }
  std::vector<std::string> details = closure.registrations;
  std::set<int> contradicted_before;
  for (const auto& [id, landmark] : map->markers())
    if (landmark.side_contradicted) contradicted_before.insert(id);
  RegisterAnchors(camera_, map, options_.metric, &details);
  for (const std::string& detail : details)
    Emit(EventType::kAnchorRegistration, current, current_map_, detail);
  for (const auto& [id, landmark] : map->markers()) {
    if (!landmark.side_contradicted || contradicted_before.count(id)) continue;
    char text[256];
    std::snprintf(text, sizeof(text),
                  "marker %d: declared side %.4g m, but its views agree at %.4g m at the map's scale: not registered "
                  "(a wrong side_m in markers.json, or the map's scale comes from a marker with a wrong side)",
                  id, landmark.side_m, landmark.measured_side_m);
    Log()->warn("{}", text);
    Emit(EventType::kAnchorSideContradicted, current, current_map_, text);
  }
}

}  // namespace monotag
