#pragma once
// Joint PnP of a rigid group of markers with a known layout (a static map, a board, a wrist
// constellation): RANSAC over the group's admitted markers and their IPPE branches, then a
// pose-only refinement over the agreeing markers. The layout resolves branches one marker
// alone cannot; a single unresolved marker never gives a pose. Quality-rejected markers with
// a pose ("assist-only") may vote between candidate poses and enter the refinement at a small
// weight, but never seed a candidate.

#include <map>
#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/rigid3.h"
#include "monotag/frontend/marker_admission.h"

namespace monotag {

struct GroupPoseOptions {
  double inlier_rms_px = 3.0;  // a marker agrees with a candidate within this RMS
  double max_rms_px = 2.5;     // the published pose explains its markers this well
  double assist_weight = 0.05;
};

struct GroupPose {
  bool valid = false;
  std::string reason = "no_markers";
  Rigid3d camera_from_group;
  double rms_px = 0.0;  // over the supporting (full-weight) markers
  double max_marker_rms_px = 0.0;
  std::vector<int> marker_ids;  // full-weight support
  std::vector<int> assist_ids;  // assist-only markers that agreed
};

GroupPose EstimateGroupPose(const Camera& camera, const std::vector<const AdmittedMarker*>& markers,
                            const std::map<int, Rigid3d>& group_from_marker, const GroupPoseOptions& options);

}  // namespace monotag
