#pragma once
// A tracked frame is anchored to its reference keyframe by the relative pose it had when it
// was tracked, so it keeps the error it had against the map of that moment (points freshly
// triangulated, keyframes not yet adjusted) after the final optimisation has corrected the
// map. Each tracked frame therefore keeps the evidence of its pose, its inlier keypoints'
// map points and the anchors it used, and is solved again against the final map.

#include <cstdint>
#include <utility>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/map.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/tracker/monocular_tracker.h"
#include "monotag/tracker/tracker_options.h"

namespace monotag {

// The inlier matches and the anchors (of `anchor_ids`) a tracked pose used.
FrameEvidence CaptureFrameEvidence(MapId map, const OrbFeatures& features,
                                   const std::vector<std::pair<int, MapPointId>>& inlier_matches,
                                   const std::vector<KeyFrameMarker>& markers, const std::vector<int>& anchor_ids,
                                   int anchors_visible);

// After a merge: evidence kept in the absorbed map names its points by the survivor's ids
// (points the merge fused away are left out).
void RenameAbsorbedEvidence(MapId absorbed, MapId survivor, const Map::AbsorbedIds& ids, FrameEvidence* evidence);

struct FramePoseSolve {
  bool ok = false;
  Rigid3d camera_from_world;
  std::vector<std::pair<int, MapPointId>> inliers;  // index into the evidence's points
  std::vector<OrbKeypoint> keypoints;               // the evidence's points as keypoints
  double marker_rms_px = 0.0;
};

// A pose-only solve from `start` against the map as it is now (points and anchors fixed), in
// two rounds, the second without the first's chi-square outliers. ok when at least
// `min_inliers` points stay within the gate and every anchor is explained within
// max_marker_rms_px; points gone from the map (fused, culled) are left out.
FramePoseSolve SolveFrameAgainstMap(const Camera& camera, const Map& map, const FrameEvidence& evidence,
                                    const Rigid3d& start, const MetricOptions& metric, double scale_factor,
                                    double chi2_threshold, int min_inliers);

}  // namespace monotag
