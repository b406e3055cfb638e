#pragma once
// The support of a published pose (docs/outputs.md: `inliers`, `rms_px`, `confidence`),
// measured on the observations that carry it: ORB inlier matches at their octave's sigma
// and anchor corners at one pixel.

#include <utility>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/ids.h"
#include "monotag/core/map.h"
#include "monotag/core/rigid3.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/tracker/tracker_options.h"

namespace monotag {

struct PoseSupport {
  double rms_px = 0.0;      // level-0 pixels, over every supporting observation
  double confidence = 0.0;  // in [0, 1]
};

struct SupportOptions {
  int full_orb_support = 80;     // inliers of a well-supported ORB pose (a keyframe's minimum)
  double orb_chi2_gate = 5.991;  // the inlier gate of the tracker
  double marker_gate_px = 2.5;   // a marker-supported pose explains its anchors within it
};

// The gates a tracker's options set: full ORB support at its keyframe minimum, its tracking
// chi-square gate, its marker RMS limit.
SupportOptions TrackerSupportOptions(const MonocularTrackerOptions& options);

class SupportMeter {
 public:
  void AddPoints(const Camera& camera, const Map& map, const std::vector<OrbKeypoint>& keypoints,
                 const std::vector<std::pair<int, MapPointId>>& matches, const Rigid3d& camera_from_world,
                 double scale_factor);
  // `used` of `visible` registered anchors supported the pose with `rms_px` over their corners.
  void AddAnchors(int used, int visible, double rms_px);
  // Confidence: for ORB, the share of a full support times the residual's margin below the
  // gate; for anchors, the share of the visible ones used times the same margin; the larger
  // of the two when both carry the pose.
  PoseSupport Result(const SupportOptions& options) const;

 private:
  int points_ = 0;
  double point_sq_px_ = 0.0, point_sq_sigma_ = 0.0;
  int anchors_used_ = 0, anchors_visible_ = 0;
  double anchor_sq_px_ = 0.0;  // over 4 corners per used anchor
};

}  // namespace monotag
