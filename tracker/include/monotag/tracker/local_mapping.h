#pragma once
// Local mapping steps, run by the tracker in frame order (synchronous, deterministic):
// new map points by triangulation between a new keyframe and its covisible keyframes, and
// the local bundle adjustment (the new keyframe and its covisible keyframes free, keyframes
// that only observe the local points fixed). Both write the map: they belong to the tracker.

#include "monotag/backend/point_bundle_adjustment.h"
#include "monotag/core/camera.h"
#include "monotag/core/map.h"

namespace monotag {

struct TriangulationOptions {
  double min_parallax_deg = 1.0;
  double max_reprojection_chi2 = 5.991;
  double scale_factor = 1.2;
};

// Triangulates free keypoints of `keyframe` against each of `neighbours` (the tracker
// passes the most covisible keyframes, or the previous one for a fresh keyframe). Returns
// the number of map points created.
int TriangulateNewPoints(const Camera& camera, Map* map, KeyFrameId keyframe, const std::vector<KeyFrameId>& neighbours,
                         const TriangulationOptions& options = {});

struct LocalBundleOptions {
  PointBundleOptions bundle;
  double chi2_threshold = 5.991;  // observations above it are removed afterwards
};

struct LocalBundleResult {
  int free_keyframes = 0;
  int fixed_keyframes = 0;
  int points = 0;
  int removed_observations = 0;
};

// Never moves the map's first keyframe (the gauge).
LocalBundleResult LocalBundleAdjustment(const Camera& camera, Map* map, KeyFrameId keyframe,
                                        const LocalBundleOptions& options = {});

}  // namespace monotag
