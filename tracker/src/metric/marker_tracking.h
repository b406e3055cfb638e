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
#include "monotag/core/option_list.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/tracker/tracker_options.h"

namespace monotag {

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
