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
#include "monotag/tracker/tracker_options.h"
#include "slam/loop_consistency.h"
#include "monotag/tracker/place_recognition.h"

namespace monotag {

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
