#pragma once
// Local mapping steps, run by the tracker in frame order (synchronous, deterministic):
// new map points by triangulation between a new keyframe and its covisible keyframes, and
// the local bundle adjustment (the new keyframe and its covisible keyframes free, keyframes
// that only observe the local points fixed). Both write the map: they belong to the tracker.

#include <functional>
#include <set>

#include "monotag/backend/marker_bundle_adjustment.h"
#include "monotag/backend/point_bundle_adjustment.h"
#include "monotag/core/camera.h"
#include "monotag/core/map.h"
#include "monotag/frontend/orb_matcher.h"
#include "monotag/tracker/tracker_options.h"

namespace monotag {

// Triangulates free keypoints of `keyframe` against each of `neighbours` (the tracker
// passes the most covisible keyframes, or the previous one for a fresh keyframe). Returns
// the number of map points created.
int TriangulateNewPoints(const Camera& camera, Map* map, KeyFrameId keyframe, const std::vector<KeyFrameId>& neighbours,
                         const TriangulationOptions& options = {});

// Points are born from two views, where a match along the epipolar line passes every test
// with a wrong depth, mostly too near (the parallax gate lets the near errors through):
// they must be found again. As in ORB-SLAM, a point created within the last
// `recent_keyframes` keyframes goes when it is matched in too few of the frames that
// predicted it, or when it is still seen by fewer than `min_observations` keyframes after
// `settle_keyframes` more. Returns the number of points erased.
int CullRecentMapPoints(Map* map, KeyFrameId newest, const PointCullingOptions& options = {});

// Keyframes that add nothing: as in ORB-SLAM, a covisible keyframe of `newest` whose points
// are (to `redundancy`) each seen by `observers` other keyframes at the same or a finer
// octave; in addition every marker it observes must be observed by `observers` other
// keyframes (marker observations are the metric evidence). The map's root, `newest`, the
// keyframes in `keep` and loop keyframes stay. `before_erase` sees each victim first (the
// caller's indices); returns how many were erased.
int CullRedundantKeyFrames(Map* map, KeyFrameId newest, const std::set<KeyFrameId>& keep,
                           const KeyFrameCullingOptions& options,
                           const std::function<void(const KeyFrame&)>& before_erase);

struct LocalBundleResult {
  int free_keyframes = 0;
  int fixed_keyframes = 0;
  int points = 0;
  int markers = 0;
  int removed_observations = 0;
  int removed_marker_observations = 0;
};

// Never moves the map's first keyframe (the gauge). In a metric map the registered markers
// seen by the window enter with the marker-corner residual (docs/method.md).
LocalBundleResult LocalBundleAdjustment(const Camera& camera, Map* map, KeyFrameId keyframe,
                                        const LocalBundleOptions& options = {});

// Every keyframe, point and registered marker of the map (the gauge keyframe fixed): after
// metricisation and as the final optimisation of a run.
LocalBundleResult GlobalBundleAdjustment(const Camera& camera, Map* map, const LocalBundleOptions& options = {});

}  // namespace monotag
