#pragma once
// Whether a marker's declared side explains where it is seen from several viewpoints.
//
// A planar marker's single-view pose scales with its side: declared k times too large, it
// is placed k times too far along every viewing ray. From one viewpoint nothing shows it;
// from several, the positions disagree unless the distances are scaled back by 1/k. With
// the camera centres c_i known in a frame whose scale other evidence fixes (the map's
// registered anchors, or a co-visible reference marker), the ratio r = true / declared side
// solves  centre = c_i + r * d_i,  d_i being the marker centre's offset from the camera at
// the declared side, in the same frame; fitted in least squares with the noisy offsets as
// the measured side (marker_side_fit.cc).

#include <Eigen/Core>
#include <vector>

namespace monotag {

struct MarkerSideView {
  Eigen::Vector3d camera_centre;  // c_i
  Eigen::Vector3d centre_offset;  // d_i: marker centre minus camera centre, at the declared side
};

struct MarkerSideFit {
  int views = 0;         // used (at least 2), after one round of outlier trimming from 4 on
  double ratio = 1.0;    // true side / declared side
  // Its standard deviation from the residuals; infinite when unobservable: fewer than two
  // views, or camera centres that vary less than four times the residuals.
  double ratio_sigma = 0.0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
};

MarkerSideFit FitMarkerSide(const std::vector<MarkerSideView>& views);

// The declared side is contradicted when the ratio is off by more than `tolerance` (a
// fraction) and by more than five standard deviations.
bool SideContradicted(const MarkerSideFit& fit, double tolerance);

}  // namespace monotag
