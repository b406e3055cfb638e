// Loop closure at keyframes: by place recognition, or by a registered anchor seen again.

#include "monotag/tracker/monocular_tracker.h"

#include <algorithm>

#include "slam/tracker_parts.h"

namespace monotag {

bool MonocularTracker::TryMarkerLoopClosure(Map* map, KeyFrameId keyframe, const PreparedFrame& current) {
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
    Emit(EventType::kMarkerLoopRejected, current, current_map_,
         evidence + "; the anchors give no pose: " + pose.reason);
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
  Emit(EventType::kMarkerLoopAccepted, current, current_map_,
       evidence + ": the ORB pose missed the anchors' by " + std::to_string(miss) + " m (" +
       std::to_string(pose.marker_ids.size()) + " anchors, " + std::to_string(pose.rms_px) +
       " px); window " + std::to_string(correction.window) + " keyframes, " +
       std::to_string(correction.edges) + " graph edges");
  return true;
}

void MonocularTracker::TryLoopClosure(Map* map, KeyFrameId keyframe, const PreparedFrame& current) {
  if (TryMarkerLoopClosure(map, keyframe, current)) return;
  if (!options_.loop.enabled) return;
  const int map_index = static_cast<int>(map->id().value());
  std::unique_ptr<LoopConsistency>& consistency = loop_consistency_[map_index];
  if (!consistency) consistency = std::make_unique<LoopConsistency>();
  const LoopResult loop =
      DetectLoop(camera_, *map, keyframe, place_index_.at(map_index), options_.loop, consistency.get());
  const std::string evidence = "keyframe " + std::to_string(keyframe.value()) + " with " +
                               std::to_string(loop.loop_keyframe.value()) + ": " + std::to_string(loop.votes) +
                               " score, " + std::to_string(loop.matches) + " matches, " +
                               std::to_string(loop.inliers) + " inliers, " + std::to_string(loop.projection_matches) +
                               " projected";
  // Candidates that reached geometric verification are recorded; empty queries are not.
  if (loop.reason == "no_candidate") return;
  Emit(EventType::kLoopDetected, current, map_index, evidence);
  if (!loop.accepted) {
    Emit(EventType::kLoopRejected, current, map_index, loop.reason);
    return;
  }
  const LoopCorrection correction = CloseLoop(map, loop, options_.loop);
  GlobalBundleAdjustment(camera_, map, options_.local_bundle);
  velocity_.translation /= correction.scale;
  Emit(EventType::kLoopAccepted, current, map_index,
       evidence + "; window " + std::to_string(correction.window) + " keyframes, " +
       std::to_string(correction.fused) + " points fused, scale " +
       std::to_string(correction.scale) + ", moved " + std::to_string(correction.translation_m) +
       ", " + std::to_string(correction.edges) + " graph edges");
}

}  // namespace monotag
