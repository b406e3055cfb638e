#pragma once
// Static markers in the visual map (metric SLAM, docs/outputs.md and docs/method.md): camera poses from the
// registered anchors of a map, joint ORB + marker pose refinement, registration of new
// anchors on a metric trajectory, and metricisation of an arbitrary-scale map. The
// functions that change a map are called by the tracker only.

#include <optional>
#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/map.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/frontend/orb_extractor.h"

namespace monotag {

// Every rule a named field with the default of docs/method.md.
struct MetricOptions {
  bool enabled = true;               // false: static markers are ignored (ORB only)
  double seed_max_rms_px = 1.0;      // a strong anchor observation may seed a metric map
  double seed_min_side_px = 20.0;
  double max_marker_rms_px = 2.5;    // a marker-supported pose explains its markers within it
  // Subset-switch veto: a marker-only pose explaining >= 2 fewer of >= 3 visible anchors and
  // jumping more than this from the prediction is refused.
  double subset_veto_jump_m = 0.05;
  int subset_veto_min_unexplained = 2;
  // Anchors that explained the pose this recently may overrule an ORB pose most of them
  // contradict (a moving or bent scene, a wrong motion model). Anchors seen again after
  // longer (a revisit) contradict a drifted map instead: loop closure corrects that.
  double anchor_override_max_gap_s = 1.0;
  double marker_sigma_px = 0.5;
  double marker_huber_px = 2.0;
  double assist_weight = 0.05;       // quality-rejected neighbours: low-weight corners only
  int scale_min_observations = 8;    // scale proposal: reliable observations ...
  int scale_min_keyframes = 3;       // ... across keyframes ...
  double scale_min_translation_m = 0.04;  // ... and marker-estimated camera translation
  double scale_max_residual_ratio = 0.1;  // alignment RMS / that translation
  int registration_min_keyframes = 2;
  double registration_min_baseline_m = 0.02;
  double registration_max_disagreement_m = 0.02;  // plus 3 % of the viewing distance
  double registration_max_disagreement_deg = 5.0;
  // Before ORB points exist (a marker-seeded map): two-view structure is tried once the
  // camera moved by this fraction of its distance to the markers (the two-view checks then
  // decide whether the parallax suffices).
  double seeded_keyframe_baseline_ratio = 0.02;
  // While two-view structure keeps failing: a marker-only keyframe after this fraction.
  double marker_keyframe_baseline_ratio = 0.1;
  // The two-view motion must agree with the marker-measured one (rotation, direction).
  double seed_max_rotation_disagreement_deg = 2.0;
  double seed_max_direction_disagreement_deg = 20.0;
  int min_map_points_for_orb = 50;
  // Interval closure at an anchor B first seen apart from the registered ones: B's views
  // measure the map's scale around B once they span this many keyframes, the translation
  // and observations of the scale proposal above, and a standard deviation this small
  // relative to the scale (from the views' corner noise, pooled from their fit RMS but taken
  // as at least the floor).
  int closure_min_keyframes = 2;
  double closure_max_sigma = 0.01;
  double closure_min_corner_sigma_px = 0.1;
  // Re-anchoring: the B-region scale is corrected over the interval A -> B only when it
  // differs from 1 by more than 3 % and more than 3 standard deviations (false: measured
  // and reported, never applied).
  bool reanchoring = true;
  double reanchor_min_discrepancy = 0.03;
  double reanchor_min_sigmas = 3.0;
  // Commit gates of a correction (after its joint bundle adjustment): the B region's median
  // point depth changes by a ratio within these bounds, this fraction of the observations
  // stays in front of the cameras, and the background reprojection RMS grows by at most
  // this much (and stays under the ceiling when it was under it).
  double reanchor_min_depth_ratio = 0.8;
  double reanchor_max_depth_ratio = 1.25;
  double reanchor_min_positive_depth = 0.98;
  double reanchor_max_rms_increase_px = 0.5;
  double reanchor_rms_ceiling_px = 3.0;
  // Transition map: strong anchor evidence this long in an arbitrary-scale map that still
  // cannot be metricised starts a separate marker-seeded map (the arbitrary one is kept).
  double transition_map_after_s = 2.0;
};

// The static-marker evidence of one frame from admission: accepted markers at full weight,
// quality-rejected ones with a pose hypothesis as assist-only evidence.
std::vector<KeyFrameMarker> StaticMarkerEvidence(const std::vector<AdmittedMarker>& admitted,
                                                 const MetricOptions& options);

// The strongest observation that may seed a metric map alone (accepted, resolved, sharp).
const KeyFrameMarker* StrongestSeed(const std::vector<KeyFrameMarker>& markers, const MetricOptions& options);

struct MarkerPose {
  bool ok = false;
  std::string reason;  // "ok", "no_registered_anchor", "unresolved_alone", "no_pose_hypothesis",
                       // "marker_rms", "subset_switch_veto"
  Rigid3d camera_from_world;
  std::vector<int> marker_ids;
  double rms_px = 0.0;
};

// The camera pose explained by the registered anchors of `map` seen in `markers`: the pose
// hypothesis (of any visible anchor, or the prediction) that explains most of them starts a
// joint solve over those it explains. An unresolved marker alone gives no pose, and a pose
// from a switched subset that jumps from the prediction is vetoed.
MarkerPose PoseFromMarkers(const Camera& camera, const Map& map, const std::vector<KeyFrameMarker>& markers,
                           const std::optional<Rigid3d>& predicted, const MetricOptions& options);

// Joint pose-only refinement: ORB matches to fixed map points and the corners of the
// registered anchors seen (fixed markers). Reports the anchors used and their RMS.
struct JointPoseResult {
  Rigid3d camera_from_world;
  std::vector<int> marker_ids;      // the anchors the joint pose explains
  std::vector<int> conflicting_ids; // full-weight anchors the ORB pose cannot explain
  double marker_rms_px = 0.0;
};
JointPoseResult RefinePoseWithMarkers(const Camera& camera, const Map& map, const OrbFeatures& features,
                                      const std::vector<std::pair<int, MapPointId>>& point_matches,
                                      const std::vector<KeyFrameMarker>& markers, const Rigid3d& camera_from_world,
                                      const MetricOptions& options);

// Registers candidate anchors of a metric map seen in its keyframes once the checks pass.
// Returns the ids registered, with a reason per id in `details`.
std::vector<int> RegisterAnchors(const Camera& camera, Map* map, const MetricOptions& options,
                                 std::vector<std::string>* details);

// Metricisation of an arbitrary-scale map (scale proposal of docs/method.md): the similarity
// that takes keyframe centres onto the marker-estimated centres of the best-observed
// anchor, committed atomically or not at all.
struct MetricisationResult {
  bool committed = false;
  std::string reason;
  int marker = -1;
  int keyframes = 0;
  int observations = 0;
  double translation_m = 0.0;
  double scale = 1.0;
  double residual_m = 0.0;
};
MetricisationResult TryMetricise(const Camera& camera, Map* map, const MetricOptions& options);


// Median distance from the camera to the markers of an observation set (for baselines).
double MedianMarkerDistance(const std::vector<KeyFrameMarker>& markers);

}  // namespace monotag
