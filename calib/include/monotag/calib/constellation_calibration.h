#pragma once
// A constellation's layout from a multi-view recording of the fixture alone (held and
// turned in front of the camera, or the camera moved around it): the marker-only
// reconstruction (pairwise marker-from-marker poses voted over resolved views, inconsistent
// IPPE branches rejected; a spanning tree by support; a corner bundle adjustment over the
// markers' and cameras' poses) with the markers' frame in one body frame. A fixture whose
// markers do not connect is refused with its components listed.

#include <map>
#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/rigid3.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/tracker/marker_reconstruction.h"

namespace monotag::calib {

struct ConstellationCalibrationOptions {
  int origin_marker = -1;  // the body frame is this marker's frame; -1: the best-seen marker
  MarkerReconstructionOptions reconstruction;
};

struct MarkerResidual {
  int id = 0;
  int views = 0;          // frames whose pose this marker supports
  double rms_px = 0.0;    // its corners against those poses
  double max_px = 0.0;
};

struct ConstellationLayout {
  std::map<int, Rigid3d> body_from_marker;
  std::map<int, double> side_m;
  int origin_marker = -1;
  int frames = 0;             // frames read
  int frames_posed = 0;       // frames with a body pose
  std::vector<MarkerResidual> residuals;
  std::map<std::pair<int, int>, int> pair_views;  // frames where both markers were admitted
  std::vector<int> never_seen;                    // declared but never admitted
};

// `frames`: each frame's admitted markers of the fixture (others are ignored).
// Throws ConfigError when the markers seen form more than one connected group (naming the
// groups), when fewer than two markers were seen, or when origin_marker is not in the layout.
ConstellationLayout CalibrateConstellation(const Camera& camera, const std::vector<FrameMarkers>& frames,
                                           const std::map<int, double>& declared_sides,
                                           const ConstellationCalibrationOptions& options);

}  // namespace monotag::calib
