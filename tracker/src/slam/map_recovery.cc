// Retrospective recovery (section `recovery`): after the final optimisation, frames that the
// forward pass could not localise, before its first localisation (prefix) or in a short gap
// between localised frames of one map, are localised in the final map by ORB matching and
// PnP against its keyframes, under gates on inliers, reprojection RMS and the spread of the
// inliers over the image. The pass reads the Atlas without changing its structure: no
// keyframe, point or forward-tracked pose moves; maps are never connected by it; nothing is
// interpolated: each pose rests on its own frame's features.

#include "monotag/tracker/monocular_tracker.h"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <set>

#include "slam/tracker_parts.h"

namespace monotag {
namespace {

// Cells of a 4x4 grid over the image that hold at least one inlier.
int OccupiedCells(const Camera& camera, const OrbFeatures& features, const FrameTrackingResult& result) {
  std::array<bool, 16> occupied{};
  for (const auto& [keypoint, point] : result.inlier_matches) {
    const Eigen::Vector2d& pixel = features.keypoints[keypoint].pixel;
    const int cx = std::clamp(static_cast<int>(4.0 * (pixel.x() + 0.5) / camera.width()), 0, 3);
    const int cy = std::clamp(static_cast<int>(4.0 * (pixel.y() + 0.5) / camera.height()), 0, 3);
    occupied[cy * 4 + cx] = true;
  }
  return static_cast<int>(std::count(occupied.begin(), occupied.end(), true));
}

// The keyframes nearest in time to `frame` (the neighbours' view of the map), at most `count`.
std::vector<KeyFrameId> KeyFramesNearInTime(const Map& map, int64_t frame, int count) {
  std::vector<std::pair<int64_t, KeyFrameId>> by_gap;
  for (const auto& [id, kf] : map.keyframes())
    by_gap.push_back({FrameGap(kf, frame), id});
  std::stable_sort(by_gap.begin(), by_gap.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<KeyFrameId> ids;
  for (size_t i = 0; i < by_gap.size() && static_cast<int>(i) < count; ++i) ids.push_back(by_gap[i].second);
  return ids;
}

}  // namespace

void MonocularTracker::HoldForRecovery(const PreparedFrame& current, const TrackedFrame& record) {
  const RecoveryOptions& o = options_.recovery;
  if (!o.enabled) return;
  const size_t index = frames_.size() - 1;
  if (record.map >= 0) {
    if (!last_localised_) first_forward_localised_ = index;
    last_localised_ = index;
    return;
  }
  if (!last_localised_) {
    // Prefix: only its last prefix_max_s can be recovered, wherever it ends.
    held_features_[index] = current.features;
    while (current.timestamp_ns - frames_[held_features_.begin()->first].timestamp_ns > SecondsToNs(o.prefix_max_s))
      held_features_.erase(held_features_.begin());
    return;
  }
  if (current.timestamp_ns - frames_[*last_localised_].timestamp_ns > SecondsToNs(o.short_gap_max_s)) {
    // Not a short gap: what it held goes.
    held_features_.erase(held_features_.upper_bound(*last_localised_), held_features_.end());
    return;
  }
  held_features_[index] = current.features;
}

void MonocularTracker::RecoverFromMap() {
  const RecoveryOptions& o = options_.recovery;
  // Without a frame localised as it came there is no prefix to speak of (the anchor pass
  // may still have posed some): nothing to recover from.
  if (!o.enabled || held_features_.empty() || !first_forward_localised_) return;
  const TimestampNs end_ns = frames_.back().timestamp_ns;
  std::vector<size_t> localised;  // after every correction and the anchor pass
  for (size_t i = 0; i < frames_.size(); ++i)
    if (frames_[i].map >= 0 && !atlas_.maps()[frames_[i].map]->empty()) localised.push_back(i);
  if (localised.empty()) return;

  struct Span {
    size_t first = 0, last = 0;
    int map = -1;
    std::string method;
    int min_inliers = 0;
  };
  std::optional<Span> span;
  const auto close_span = [&] {
    if (!span) return;
    const TrackedFrame& first = frames_[span->first];
    Emit(EventType::kRecovery, first.frame, first.timestamp_ns, span->map,
         span->method + ": frames " + std::to_string(first.frame) + " to " + std::to_string(frames_[span->last].frame) +
             " localised in the final map by ORB matching and PnP, at least " + std::to_string(span->min_inliers) +
             " inliers");
    span.reset();
  };

  for (auto& [index, features] : held_features_) {
    TrackedFrame& t = frames_[index];
    if (t.map >= 0) continue;  // posed by the anchor pass
    const auto next = std::upper_bound(localised.begin(), localised.end(), index);
    std::string method;
    int map_index = -1;
    std::vector<int64_t> neighbours;
    if (index < *first_forward_localised_) {
      // Before the first frame localised as it came (a two-view start poses its reference
      // frame only later): the prefix, recovered into the map that frame started.
      const TrackedFrame& first = frames_[*first_forward_localised_];
      if (first.map < 0 || first.timestamp_ns - t.timestamp_ns > SecondsToNs(o.prefix_max_s)) continue;
      method = "prefix-pnp";
      map_index = first.map;
      neighbours = {first.frame};
    } else if (next == localised.begin()) {
      continue;
    } else {
      const size_t before = *(next - 1);
      if (next == localised.end() || frames_[before].map != frames_[*next].map ||
          frames_[*next].timestamp_ns - frames_[before].timestamp_ns > SecondsToNs(o.short_gap_max_s))
        continue;  // open-ended, across maps (never connected by this pass), or not short
      method = "short-gap-pnp";
      map_index = frames_[*next].map;
      neighbours = {frames_[before].frame, frames_[*next].frame};
    }
    const Map& map = *atlas_.maps()[map_index];
    std::vector<KeyFrameId> candidates;
    for (const int64_t neighbour : neighbours)
      for (const KeyFrameId id : KeyFramesNearInTime(map, neighbour, options_.relocalization_keyframes))
        if (std::find(candidates.begin(), candidates.end(), id) == candidates.end()) candidates.push_back(id);
    if (const auto place = place_index_.find(static_cast<int>(map.id().value())); place != place_index_.end()) {
      std::vector<std::pair<double, KeyFrameId>> places;
      for (const auto& [k, score] : place->second.Scores(features.descriptors))
        if (map.HasKeyFrame(k) && std::find(candidates.begin(), candidates.end(), k) == candidates.end())
          places.push_back({score, k});
      std::stable_sort(places.begin(), places.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      for (size_t i = 0; i < places.size() && static_cast<int>(i) < options_.relocalization_places; ++i)
        candidates.push_back(places[i].second);
    }

    PreparedFrame frame;
    frame.frame = t.frame;
    frame.timestamp_ns = t.timestamp_ns;
    frame.features = std::move(features);
    for (const KeyFrameId candidate : candidates) {
      const FrameTrackingResult result = RelocalizeAgainst(map, frame, candidate);
      if (!result.ok || result.inliers < o.min_inliers || OccupiedCells(camera_, frame.features, result) < o.min_grid_cells)
        continue;
      TrackedFrame support = t;
      SetSupport(map, frame, result.inlier_matches, result.camera_from_world, &support);
      if (!(support.rms_px <= o.max_rms_px)) continue;
      // Every inlier in front of the camera.
      bool in_front = true;
      for (const auto& [keypoint, point] : result.inlier_matches)
        in_front = in_front && (result.camera_from_world * map.map_point(point).position_world).z() > 0.0;
      if (!in_front) continue;

      Map& mutable_map = *atlas_.maps()[map_index];
      mutable_map.SetFrameAnchor(FrameId(t.frame),
                                 {candidate, result.camera_from_world * map.keyframe(candidate).camera_from_world.Inverse()});
      t = support;
      t.map = map_index;
      t.reason = "ok";
      t.source = "orb";
      t.inliers = result.inliers;
      t.metric_at_capture = map.metric();  // posed in the final map directly, never at another scale
      t.recovered = FrameRecovery{method, result.inliers, t.rms_px, NsToSeconds(end_ns - t.timestamp_ns)};
      if (span && (span->map != map_index || span->method != method || index != span->last + 1)) close_span();
      if (!span) span = Span{index, index, map_index, method, result.inliers};
      span->last = index;
      span->min_inliers = std::min(span->min_inliers, result.inliers);
      break;
    }
  }
  close_span();
  held_features_.clear();
}

}  // namespace monotag
