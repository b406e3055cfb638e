// Retrospective recovery (section `recovery`): after the final optimisation, frames that the
// forward pass could not localise, before its first localisation (prefix) or in a short gap
// between localised frames of one map, are localised in the final map by ORB matching and
// PnP against its keyframes, or tracked from a neighbour's pose when that misses, under
// gates on inliers, reprojection RMS and the spread of the inliers over the image. When
// metric poses are wanted, a frame posed only in a map without metric scale counts as not
// localised: the metric map may pose it from its own features (it then leaves the other
// map). The pass reads the Atlas without changing its structure: no keyframe, point or
// forward-tracked pose moves; maps are never connected by it; nothing is interpolated: each
// pose rests on its own frame's features.

#include "monotag/tracker/monocular_tracker.h"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <map>
#include <optional>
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

bool MonocularTracker::LocalisedForRecovery(int map_index, bool metric) const {
  return map_index >= 0 && (metric || !options_.metric.enabled);
}

void MonocularTracker::HoldForRecovery(const PreparedFrame& current, const TrackedFrame& record) {
  const RecoveryOptions& o = options_.recovery;
  if (!o.enabled) return;
  const size_t index = frames_.size() - 1;
  const bool posed = record.map >= 0;
  if (posed && !first_posed_) first_posed_ = index;
  if (LocalisedForRecovery(record.map, record.metric_at_capture)) {
    last_localised_ = last_posed_ = index;
    return;
  }
  if (!last_localised_) {
    // Prefix: only its last prefix_max_s can be recovered, wherever it ends. Frames posed at
    // an arbitrary scale are not held there: a run whose maps never become metric would
    // hold seconds of features for nothing (no_markers in mode full: +51 MB).
    if (posed) {
      last_posed_ = index;
      return;
    }
    held_features_[index] = current.features;
    while (current.timestamp_ns - frames_[held_features_.begin()->first].timestamp_ns > SecondsToNs(o.prefix_max_s))
      held_features_.erase(held_features_.begin());
    return;
  }
  // A gap may also end at a frame posed at an arbitrary scale (its map may become metric);
  // without one within short_gap_max_s it is not short, and what it held goes.
  if (!posed && current.timestamp_ns - frames_[*last_posed_].timestamp_ns > SecondsToNs(o.short_gap_max_s)) {
    held_features_.erase(held_features_.upper_bound(*last_posed_), held_features_.end());
    return;
  }
  if (posed) last_posed_ = index;
  // Only frames that a short gap after the last localised frame may hold.
  if (current.timestamp_ns - frames_[*last_localised_].timestamp_ns <= SecondsToNs(o.short_gap_max_s))
    held_features_[index] = current.features;
}

void MonocularTracker::RecoverFromMap() {
  const RecoveryOptions& o = options_.recovery;
  if (!o.enabled || held_features_.empty()) return;
  const TimestampNs end_ns = frames_.back().timestamp_ns;
  std::vector<size_t> localised;  // after every correction and the anchor pass
  const auto localised_in_final_map = [&](const TrackedFrame& f) {
    return f.map >= 0 && !atlas_.maps()[f.map]->empty() && LocalisedForRecovery(f.map, atlas_.maps()[f.map]->metric());
  };
  for (size_t i = 0; i < frames_.size(); ++i)
    if (localised_in_final_map(frames_[i])) localised.push_back(i);
  // The prefix ends at the first frame localised as it came or after (a two-view start
  // poses its reference frame only later, the anchor pass some others); without one there
  // is no prefix to speak of, and nothing to recover from.
  if (!first_posed_) return;
  const auto first_forward = std::find_if(localised.begin(), localised.end(),
                                          [&](size_t i) { return i >= *first_posed_ && !frames_[i].recovered; });
  if (first_forward == localised.end()) return;

  // Where a frame may be recovered: the map, the method, and the frames whose nearest
  // keyframes are tried first.
  struct Target {
    int map = -1;
    std::string method;
    std::vector<int64_t> neighbours;
  };
  const auto target_of = [&](size_t index) -> std::optional<Target> {
    const TrackedFrame& t = frames_[index];
    if (index < *first_forward) {
      // Before the first frame localised as it came (a two-view start poses its reference
      // frame only later): the prefix, recovered into the map that frame started.
      const TrackedFrame& first = frames_[*first_forward];
      if (first.map < 0 || first.timestamp_ns - t.timestamp_ns > SecondsToNs(o.prefix_max_s)) return std::nullopt;
      return Target{first.map, "prefix-pnp", {first.frame}};
    }
    const auto next = std::upper_bound(localised.begin(), localised.end(), index);
    if (next == localised.begin() || next == localised.end()) return std::nullopt;  // open-ended
    const size_t before = *(next - 1);
    // Across maps (never connected by this pass), or not short.
    if (frames_[before].map != frames_[*next].map ||
        frames_[*next].timestamp_ns - frames_[before].timestamp_ns > SecondsToNs(o.short_gap_max_s))
      return std::nullopt;
    return Target{frames_[*next].map, "short-gap-pnp", {frames_[before].frame, frames_[*next].frame}};
  };

  std::map<size_t, KeyFrameId> recovered_on;  // frames recovered here -> keyframe their pose hangs on
  std::set<size_t> found_by_search;            // ... of them, those matched against whole keyframes
  // The recovery gates; a pose that passes them is the frame's.
  const auto accept = [&](size_t index, const Target& target, const PreparedFrame& frame,
                          const FrameTrackingResult& result, KeyFrameId reference, bool by_search) {
    const Map& map = *atlas_.maps()[target.map];
    if (!result.ok || result.inliers < o.min_inliers || OccupiedCells(camera_, frame.features, result) < o.min_grid_cells)
      return false;
    TrackedFrame& t = frames_[index];
    TrackedFrame support = t;
    SetSupport(map, frame, result.inlier_matches, result.camera_from_world, &support);
    if (!(support.rms_px <= o.max_rms_px)) return false;
    // Every inlier in front of the camera.
    for (const auto& [keypoint, point] : result.inlier_matches)
      if ((result.camera_from_world * map.map_point(point).position_world).z() <= 0.0) return false;

    if (t.map >= 0) atlas_.maps()[t.map]->RemoveFrameAnchor(FrameId(t.frame));
    atlas_.maps()[target.map]->SetFrameAnchor(
        FrameId(t.frame), {reference, result.camera_from_world * map.keyframe(reference).camera_from_world.Inverse()});
    t = support;
    t.map = target.map;
    t.reason = "ok";
    t.source = "orb";
    t.inliers = result.inliers;
    t.metric_at_capture = map.metric();  // posed in the final map directly, never at another scale
    t.recovered = FrameRecovery{target.method, result.inliers, t.rms_px, NsToSeconds(end_ns - t.timestamp_ns)};
    recovered_on[index] = reference;
    if (by_search) found_by_search.insert(index);
    return true;
  };
  // A neighbouring frame's pose in the target map guides the search as the forward
  // tracker's motion model does (projection of the local map around the keyframe its pose
  // hangs on, pose-only refinement): a frame next to a tracked one, or to one matched
  // against whole keyframes, is found where that matching missed it. Never from a pose
  // found this way (a chain of such steps drifts off as its matches thin out); the pose
  // rests on this frame's own matches alone.
  const auto track_from = [&](size_t index, size_t neighbour, const Target& target, const PreparedFrame& frame) {
    const TrackedFrame& n = frames_[neighbour];
    const Map& map = *atlas_.maps()[target.map];
    const bool anchored = found_by_search.count(neighbour) || (localised_in_final_map(n) && !recovered_on.count(neighbour));
    if (n.map != target.map || !anchored) return false;
    std::optional<Rigid3d> predicted = CameraFromWorld(n);
    if (!predicted) return false;
    // The motion from the frame beyond the neighbour to it, applied once more: a turn at
    // 150 deg/s moves the view by 5 deg a frame, more than the projection search spans.
    const size_t beyond = neighbour > index ? neighbour + 1 : neighbour - 1;  // past the end before frame 0
    if (beyond < frames_.size() && frames_[beyond].map == target.map)
      if (const std::optional<Rigid3d> previous = CameraFromWorld(frames_[beyond]))
        predicted = (*predicted * previous->Inverse()) * *predicted;
    const KeyFrameId reference = recovered_on.count(neighbour) ? recovered_on.at(neighbour)
                                                                : KeyFramesNearInTime(map, n.frame, 1).front();
    const FrameTrackingResult result = TrackFrame(camera_, map, LocalPointsAround(map, reference), frame.features,
                                                  *predicted, options_.tracking);
    return accept(index, target, frame, result, reference, false);
  };

  const auto recover = [&](size_t index, OrbFeatures& features, bool search_keyframes, std::optional<size_t> neighbour) {
    const TrackedFrame& t = frames_[index];
    if (localised_in_final_map(t)) return;  // posed by the anchor pass, or metric since, or here
    const std::optional<Target> target = target_of(index);
    if (!target) return;
    const Map& map = *atlas_.maps()[target->map];
    PreparedFrame frame;
    frame.frame = t.frame;
    frame.timestamp_ns = t.timestamp_ns;
    frame.features = std::move(features);
    bool done = false;
    std::vector<KeyFrameId> candidates;
    // The keyframe a neighbour recovered here was matched against sees what this frame sees
    // more surely than the keyframes near the gap's ends: a frame of a fast turn, between
    // two recovered ones, may match it alone. Matched as whole keyframes are, the neighbour
    // only chooses which keyframe is tried.
    if (neighbour)
      if (const auto on = recovered_on.find(*neighbour); on != recovered_on.end() && map.HasKeyFrame(on->second))
        candidates.push_back(on->second);
    if (search_keyframes) {
      for (const int64_t n : target->neighbours)
        for (const KeyFrameId id : KeyFramesNearInTime(map, n, options_.relocalization_keyframes))
          if (std::find(candidates.begin(), candidates.end(), id) == candidates.end()) candidates.push_back(id);
      if (const auto place = place_index_.find(static_cast<int>(map.id().value())); place != place_index_.end()) {
        std::vector<std::pair<double, KeyFrameId>> places;
        for (const auto& [k, score] : place->second.Scores(frame.features.descriptors))
          if (map.HasKeyFrame(k) && std::find(candidates.begin(), candidates.end(), k) == candidates.end())
            places.push_back({score, k});
        std::stable_sort(places.begin(), places.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
        for (size_t i = 0; i < places.size() && static_cast<int>(i) < options_.relocalization_places; ++i)
          candidates.push_back(places[i].second);
      }
    }
    for (const KeyFrameId candidate : candidates)
      if ((done = accept(index, *target, frame, RelocalizeAgainst(map, frame, candidate, o.search_consensus), candidate, true))) break;
    if (!done && neighbour && *neighbour < frames_.size()) track_from(index, *neighbour, *target, frame);
    features = std::move(frame.features);
  };
  // Forward, each frame after the previous one; then backward, the frames before a pose.
  for (auto& [index, features] : held_features_)
    recover(index, features, true, index > 0 ? std::optional<size_t>(index - 1) : std::nullopt);
  for (auto it = held_features_.rbegin(); it != held_features_.rend(); ++it)
    recover(it->first, it->second, false, it->first + 1);
  held_features_.clear();

  // A recovery event per span of consecutive frames recovered into one map by one method.
  for (auto it = recovered_on.begin(); it != recovered_on.end();) {
    const TrackedFrame& first = frames_[it->first];
    size_t last = it->first;
    int min_inliers = first.inliers;
    for (++it; it != recovered_on.end() && it->first == last + 1 && frames_[it->first].map == first.map &&
               frames_[it->first].recovered->method == first.recovered->method;
         ++it) {
      last = it->first;
      min_inliers = std::min(min_inliers, frames_[last].inliers);
    }
    Emit(EventType::kRecovery, first.frame, first.timestamp_ns, first.map,
         first.recovered->method + ": frames " + std::to_string(first.frame) + " to " +
             std::to_string(frames_[last].frame) + " localised in the final map by ORB matching and PnP, at least " +
             std::to_string(min_inliers) + " inliers");
  }
}

}  // namespace monotag
