// The final pass of the metric-anchor layer: frames the forward pass left without a metric
// pose (untracked, or tracked in a map that never became metric) that see registered anchors
// of a final metric map get the pose those anchors give alone, under the same rules as
// marker-only tracking (PoseFromMarkers: consensus over the anchors in view, an unresolved
// marker never alone, corner RMS within metric.max_marker_rms_px). Nothing is interpolated:
// each pose rests on its own frame's corners.

#include "monotag/tracker/monocular_tracker.h"

#include <cstdlib>

#include "slam/tracker_parts.h"

namespace monotag {
namespace {

// The keyframe nearest in time: the frame follows it as tracked frames follow theirs.
KeyFrameId NearestKeyFrame(const Map& map, int64_t frame) {
  KeyFrameId nearest = map.keyframes().begin()->first;
  int64_t best = -1;
  for (const auto& [id, kf] : map.keyframes()) {
    const int64_t gap = FrameGap(kf, frame);
    if (best < 0 || gap < best) best = gap, nearest = id;
  }
  return nearest;
}

}  // namespace

void MonocularTracker::RecoverFromAnchors() {
  if (!options_.metric.enabled || !options_.metric.recover_from_anchors || frames_.empty()) return;
  const TimestampNs end_ns = frames_.back().timestamp_ns;
  int span_start = -1, span_map = -1;
  const auto close_span = [&](size_t end) {
    if (span_start < 0) return;
    const TrackedFrame& first = frames_[span_start];
    Emit(EventType::kRecovery, first.frame, first.timestamp_ns, span_map,
         "anchor-pose: frames " + std::to_string(first.frame) + " to " + std::to_string(frames_[end - 1].frame) +
             " posed by the registered anchors of the final map");
    span_start = -1;
  };
  for (size_t i = 0; i < frames_.size(); ++i) {
    TrackedFrame& t = frames_[i];
    const std::vector<KeyFrameMarker> markers = std::move(t.markers_without_metric_pose);
    t.markers_without_metric_pose.clear();
    const bool metric_pose = t.map >= 0 && atlas_.maps()[t.map]->metric();
    std::optional<MarkerPose> best;
    int best_map = -1;
    if (!metric_pose && !markers.empty()) {
      for (size_t m = 0; m < atlas_.maps().size(); ++m) {
        const Map& map = *atlas_.maps()[m];
        if (map.empty() || !map.metric()) continue;
        MarkerPose pose = PoseFromMarkers(camera_, map, markers, std::nullopt, options_.metric);
        if (pose.ok && (!best || pose.marker_ids.size() > best->marker_ids.size())) {
          best = std::move(pose);
          best_map = static_cast<int>(m);
        }
      }
    }
    if (!best) {
      close_span(i);
      continue;
    }
    if (span_start >= 0 && span_map != best_map) close_span(i);
    if (span_start < 0) span_start = static_cast<int>(i), span_map = best_map;
    Map& map = *atlas_.maps()[best_map];
    const KeyFrameId reference = NearestKeyFrame(map, t.frame);
    if (t.map >= 0) atlas_.maps()[t.map]->RemoveFrameAnchor(FrameId(t.frame));
    map.SetFrameAnchor(FrameId(t.frame),
                       {reference, best->camera_from_world * map.keyframe(reference).camera_from_world.Inverse()});
    t.map = best_map;
    t.reason = "ok";
    t.source = "marker";
    t.metric_at_capture = true;  // posed metric directly, never at arbitrary scale
    t.inliers = 4 * static_cast<int>(best->marker_ids.size());
    t.marker_ids = best->marker_ids;
    t.marker_rms_px = best->rms_px;
    PreparedFrame evidence;
    evidence.frame = t.frame;
    evidence.markers = markers;
    SetSupport(map, evidence, {}, best->camera_from_world, &t);
    t.recovered = FrameRecovery{"anchor-pose", t.inliers, best->rms_px, NsToSeconds(end_ns - t.timestamp_ns)};
  }
  close_span(frames_.size());
}

}  // namespace monotag
