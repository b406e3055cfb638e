#pragma once
// Loop closure (run by the tracker after a keyframe, in frame order): place-recognition
// candidates that are neither recent nor covisible, geometric verification by a seeded
// Sim(3) RANSAC over 3-D/3-D matches of the two keyframes' map points (SE(3) once the map is
// metric: only markers and validated re-anchoring may change a metric scale), a guided
// projection check of the loop's neighbourhood, then the correction: the current window is
// moved onto the loop, duplicates are fused, and the essential graph (spanning tree, strong
// covisibility, loop edges) distributes the rest. The caller follows with a global BA.

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/map.h"
#include "monotag/tracker/loop_consistency.h"
#include "monotag/tracker/place_recognition.h"

namespace monotag {

struct LoopOptions {
  bool enabled = true;
  int min_keyframe_gap = 15;      // candidates are at least this many keyframes older
  // Candidates score at least this fraction of the least similar covisible keyframe.
  double place_score_ratio = 1.0;
  int place_reference_weight = 30;  // covisible keyframes sharing this many points set the bar
  int max_candidates = 3;
  // Candidates consistent with those of this many previous keyframes in a row; a candidate's
  // neighbourhood is itself and the keyframes sharing `consistency_group_weight` points with
  // it. ORB-SLAM asks for 3; at a keyframe per 8 frames or faster, 2 is a revisit seen for
  // about half a second (3 put room_loop's closure on its last keyframe).
  int min_consistency = 2;
  int consistency_group_weight = 15;
  int min_matches = 50;           // descriptor matches between the two keyframes' points
  int min_inliers = 40;           // RANSAC inliers (both reprojections within chi2 9.21)
  int ransac_iterations = 300;
  int min_projection_matches = 80;  // the loop neighbourhood seen from the corrected pose
  int covisibility_edge_weight = 100;
  // Marker-assisted loops (metric maps): a keyframe that sees a registered anchor again,
  // away from every keyframe that saw it before, closes a loop onto the anchor's pose when
  // its ORB pose misses the anchor by more than this (camera centre).
  bool markers = true;
  double marker_min_correction_m = 0.005;
};

struct LoopResult {
  bool accepted = false;
  std::string reason;  // "ok" or why the best candidate was rejected ("no_candidate" ...)
  KeyFrameId keyframe, loop_keyframe;
  int votes = 0;  // place-recognition score of the loop keyframe
  int matches = 0, inliers = 0, projection_matches = 0;
  Sim3d current_from_loop;  // camera frames of the two keyframes
  std::vector<std::pair<MapPointId, MapPointId>> fused;  // current's point -> loop's point
  std::vector<std::pair<int, MapPointId>> projected;     // current keypoint -> loop-side point
};

// Geometric verification of a place match between `keyframe` of `current_map` and
// `candidate` of `candidate_map` (the same map for a loop, another one for a merge):
// descriptor matches of their map points, the seeded RANSAC, the guided projection check.
LoopResult VerifyPlace(const Camera& camera, const Map& current_map, KeyFrameId keyframe, const Map& candidate_map,
                       KeyFrameId candidate, bool estimate_scale, const LoopOptions& options);

// The best-scoring keyframes of `candidate_index` (not in `excluded`) that look at least as
// similar to `keyframe` as its least similar well-covisible keyframe does in `own_index`;
// with their rounded scores, best first, at most `limit`.
std::vector<std::pair<KeyFrameId, int>> PlaceCandidates(const Map& map, KeyFrameId keyframe,
                                                        const KeyFrameIndex& own_index,
                                                        const KeyFrameIndex& candidate_index,
                                                        const std::set<KeyFrameId>& excluded,
                                                        const LoopOptions& options, size_t limit);

// Place candidates of `keyframe` that `consistency` lets through (the tracker keeps one per
// map, fed with every keyframe in order), the best `max_candidates` verified.
LoopResult DetectLoop(const Camera& camera, const Map& map, KeyFrameId keyframe, const KeyFrameIndex& index,
                      const LoopOptions& options, LoopConsistency* consistency);

struct LoopCorrection {
  double scale = 1.0;           // applied to the current window
  double translation_m = 0.0;   // how far the current keyframe moved
  int window = 0, fused = 0, edges = 0;
};

LoopCorrection CloseLoop(Map* map, const LoopResult& loop, const LoopOptions& options);

}  // namespace monotag
