// Map merging at keyframes: by place recognition, or through a common registered anchor.

#include "monotag/tracker/monocular_tracker.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "slam/frame_refinement.h"
#include "slam/frame_tracker.h"
#include "slam/map_merging.h"
#include "slam/tracker_parts.h"

namespace monotag {

void MonocularTracker::TryMapMerge(KeyFrameId keyframe, const PreparedFrame& current) {
  Map& map = *atlas_.maps()[current_map_];
  const int current_index = current_map_;
  // A map whose scale a closure contradicted takes part in no merge: its keyframe ids mark
  // the contradicted stretch, and merged keyframes would land in it.
  if (map.scale_contradicted()) return;
  // Merges through a verified place match unless a common anchor disagrees with it.
  const auto merge_through = [&](int other_index, const LoopResult& place, const std::string& evidence) {
    Map& other = *atlas_.maps()[other_index];
    const double disagreement =
        CommonAnchorDisagreement(map, other, CurrentWorldFromOtherWorld(map, keyframe, other, place));
    if (disagreement > options_.merge_max_anchor_disagreement_m) {
      Emit(EventType::kMergeRejected, current, current_index,
           evidence + "; a common anchor disagrees by " + std::to_string(disagreement) + " m");
      return false;
    }
    const bool current_survives = CurrentMapSurvives(map, current_index, other, other_index);
    AdoptMerge(current_index, other_index, MergeMaps(&map, keyframe, &other, place, current_survives), evidence,
               current);
    return true;
  };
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
          Emit(EventType::kMergeRejected, current, current_index,
               evidence + "; " + place.reason);
        continue;
      }
      if (merge_through(other_index, place, evidence)) return;
    }
    // A weak map holds too few points for keypoint-to-keypoint matches; the metric map may
    // still place its frame. Without markers no map is metric: a newer map joins an older one.
    const bool joinable = other.metric() || (!options_.metric.enabled && other_index < current_index);
    if (options_.merge_by_frame && !map.metric() && joinable) {
      LoopResult place;
      std::string evidence;
      if (PlaceByFrame(keyframe, current, other_index, &place, &evidence) && merge_through(other_index, place, evidence))
        return;
    }
  }
}

bool MonocularTracker::PlaceByFrame(KeyFrameId keyframe, const PreparedFrame& current, int other_index,
                                    LoopResult* place, std::string* evidence) {
  const Map& map = *atlas_.maps()[current_map_];
  const Map& other = *atlas_.maps()[other_index];
  KeyFrameId placed_on;
  const FrameTrackingResult found =
      RelocalizeByPlaces(other, current, {}, options_.relocalization_other_map_places, &placed_on);
  if (!found.ok || found.inliers < options_.merge_frame_min_inliers ||
      found.inliers < options_.merge_frame_min_inlier_ratio * reference_tracked_)
    return false;
  // The scale: along each keypoint with a point in both maps, the ratio of the two depths.
  const KeyFrame& kf = map.keyframe(keyframe);
  struct DepthPair {
    MapPointId current, other;
    double ratio;
  };
  std::vector<DepthPair> pairs;
  for (const auto& [keypoint, point] : found.inlier_matches) {
    const MapPointId own = kf.point_of_keypoint[keypoint];
    if (!own.valid() || !map.HasMapPoint(own)) continue;
    const double depth = (kf.camera_from_world * map.map_point(own).position_world).z();
    const double depth_other = (found.camera_from_world * other.map_point(point).position_world).z();
    if (depth > 0.0 && depth_other > 0.0) pairs.push_back({own, point, depth / depth_other});
  }
  *evidence = "keyframe " + std::to_string(keyframe.value()) + " placed by " + MapName(other_index) + " keyframe " +
              std::to_string(placed_on.value()) + ": " + std::to_string(found.inliers) + " inliers, ";
  if (pairs.empty()) {
    Emit(EventType::kMergeRejected, current, current_map_, *evidence + "no point seen by both maps");
    return false;
  }
  std::vector<double> ratios;
  for (const DepthPair& p : pairs) ratios.push_back(p.ratio);
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  const double scale = ratios[ratios.size() / 2];
  const auto agreeing = static_cast<size_t>(std::count_if(pairs.begin(), pairs.end(), [&](const DepthPair& p) {
    return std::abs(p.ratio / scale - 1.0) <= options_.merge_frame_depth_tolerance;
  }));
  *evidence += std::to_string(agreeing) + " of " + std::to_string(pairs.size()) + " points in both agree on scale " +
               std::to_string(scale);
  // Most pairs must agree: a map whose points scatter in depth has no scale to carry over.
  if (static_cast<int>(agreeing) < options_.merge_frame_min_depth_pairs || 2 * agreeing < pairs.size()) {
    Emit(EventType::kMergeRejected, current, current_map_, *evidence);
    return false;
  }
  // Every pair is one feature seen through one keypoint: the weak map's point, wherever its
  // depth, joins the metric map's.
  place->fused.clear();
  for (const DepthPair& p : pairs) place->fused.push_back({p.current, p.other});
  place->accepted = true;
  place->reason = "ok";
  place->keyframe = keyframe;
  place->loop_keyframe = placed_on;
  place->inliers = static_cast<int>(agreeing);
  place->projection_matches = found.inliers;
  // The loop keyframe's camera -> this keyframe's camera, at the current map's scale.
  place->current_from_loop = Sim3d(scale, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero()) *
                             Sim3d(found.camera_from_world * other.keyframe(placed_on).camera_from_world.Inverse());
  place->projected.clear();
  for (const auto& [keypoint, point] : found.inlier_matches)
    if (!kf.point_of_keypoint[keypoint].valid()) place->projected.push_back({keypoint, point});
  return true;
}

void MonocularTracker::TryAnchorMerge(KeyFrameId keyframe, const PreparedFrame& current) {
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
      Emit(EventType::kMergeRejected, current, current_index,
           evidence + "; another common anchor disagrees by " + std::to_string(disagreement) + " m");
      continue;
    }
    const bool current_survives = CurrentMapSurvives(map, current_index, other, other_index);
    AdoptMerge(current_index, other_index, MergeMapsThroughAnchor(&map, keyframe, &other, marker, current_survives),
               evidence, current);
    return;
  }
}

void MonocularTracker::AdoptMerge(int current_index, int other_index, const MapMergeResult& merge,
                                  const std::string& evidence, const PreparedFrame& current) {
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
  for (auto& [index, kept] : frame_evidence_)
    RenameAbsorbedEvidence(atlas_.maps()[absorbed]->id(), merged.id(), merge.ids, &kept);
  current_map_ = survivor;
  reference_keyframe_ = merge.current_keyframe;
  last_pose_ = merged.keyframe(merge.current_keyframe).camera_from_world;
  if (!merge.current_survives) velocity_.translation *= merge.scale;
  Emit(EventType::kMapMerge, current, survivor,
       MapName(absorbed) + " into " + MapName(survivor) + " (" + evidence + "), scale " +
       std::to_string(merge.scale) + ", " + std::to_string(merge.fused) + " points fused, " +
       std::to_string(merge.ids.keyframes.size()) + " keyframes moved");
}

}  // namespace monotag
