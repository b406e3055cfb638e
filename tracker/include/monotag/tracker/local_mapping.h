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

namespace monotag {

struct TriangulationOptions {
  // ORB-SLAM's strict ratio for new points: along an epipolar line in a repetitive texture a
  // looser ratio admits wrong matches, which become points at wrong depths.
  EpipolarMatchOptions matching{0.004, 50, 0.6};
  double max_scale_inconsistency = 1.8;  // distance ratio of the two views against their octaves
  int orientation_bins = 30;             // matches outside the three main rotation bins go
  double min_parallax_deg = 1.0;
  double min_baseline_depth_ratio = 0.01;  // keyframe pairs closer than this skip
  double max_reprojection_chi2 = 5.991;
  double scale_factor = 1.2;
};

// Triangulates free keypoints of `keyframe` against each of `neighbours` (the tracker
// passes the most covisible keyframes, or the previous one for a fresh keyframe). Returns
// the number of map points created.
int TriangulateNewPoints(const Camera& camera, Map* map, KeyFrameId keyframe, const std::vector<KeyFrameId>& neighbours,
                         const TriangulationOptions& options = {});

struct PointCullingOptions {
  double min_found_ratio = 0.25;  // matched / predicted in view
  int min_observations = 3;       // keyframes, once `settle_keyframes` have followed its creation
  int settle_keyframes = 2;
  int recent_keyframes = 3;       // older points have proven themselves and are kept
};

// Points are born from two views, where a match along the epipolar line passes every test
// with a wrong depth, mostly too near (the parallax gate lets the near errors through):
// they must be found again. As in ORB-SLAM, a point created within the last
// `recent_keyframes` keyframes goes when it is matched in too few of the frames that
// predicted it, or when it is still seen by fewer than `min_observations` keyframes after
// `settle_keyframes` more. Returns the number of points erased.
int CullRecentMapPoints(Map* map, KeyFrameId newest, const PointCullingOptions& options = {});

struct KeyFrameCullingOptions {
  double redundancy = 0.9;  // fraction of its points seen elsewhere
  int observers = 3;        // other keyframes, at the same or a finer scale
};

// Keyframes that add nothing: as in ORB-SLAM, a covisible keyframe of `newest` whose points
// are (to `redundancy`) each seen by `observers` other keyframes at the same or a finer
// octave; in addition every marker it observes must be observed by `observers` other
// keyframes (marker observations are the metric evidence). The map's root, `newest`, the
// keyframes in `keep` and loop keyframes stay. `before_erase` sees each victim first (the
// caller's indices); returns how many were erased.
int CullRedundantKeyFrames(Map* map, KeyFrameId newest, const std::set<KeyFrameId>& keep,
                           const KeyFrameCullingOptions& options,
                           const std::function<void(const KeyFrame&)>& before_erase);

struct LocalBundleOptions {
  PointBundleOptions bundle;
  MarkerBundleOptions markers;    // corner sigma and Huber (metric maps)
  double chi2_threshold = 5.991;  // observations above it are removed afterwards
  double max_marker_rms_px = 7.5; // marker observations above it leave their keyframe
  int temporal_neighbours = 4;    // metric maps: previous keyframes joining the window
  int max_local_keyframes = 10;   // the new keyframe and its most covisible ones are free
};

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
