#pragma once
// The map's scale around a static marker from where each keyframe sees its centre: the
// bearing (exact to a fraction of a pixel) and the range (from the marker's apparent size
// at its declared side). Neither depends on which IPPE flip is the marker's pose, so a small
// marker that stays ambiguous in every view still measures the scale: the map positions of
// the cameras and the metric vectors to the marker meet at one point only at the right
// scale. The interval closure uses it where the markers' own camera centres cannot.

#include <map>
#include <vector>

#include "monotag/core/map.h"

namespace monotag {

struct AnchorRangeView {
  KeyFrameId keyframe;
  Eigen::Vector3d centre_map;          // the camera centre in the map
  Eigen::Vector3d to_marker_world;     // camera -> marker centre, metres, world-oriented
  double range_sigma_m = 0.0;          // along the ray
  double lateral_sigma_m = 0.0;        // across it
};

// Every full-weight view of each marker, one per keyframe. A view whose flips disagree on
// the marker's position takes their mean, its range uncertainty widened by half their
// spread; the corner noise is the view's fit RMS, at least `min_corner_sigma_px`.
std::map<int, std::vector<AnchorRangeView>> AnchorRangeViews(const Map& map, double min_corner_sigma_px);

struct RangeScaleFit {
  bool usable = false;
  double scale = 1.0;        // metres per map unit around the marker
  double sigma = 0.0;        // its standard deviation (absolute)
  double travel_m = 0.0;     // the largest metric camera travel relative to the marker
  int views = 0;             // kept after the outlier trimming
};

// Weighted least squares for the marker's map position X and the map units per metre k in
// X = centre_map + k * to_marker_world over the views, dropping the worst view while it is
// beyond the 99 % chi-square of 3 dof (at most half of them); the covariance is inflated by
// the residuals when they exceed the stated noise.
RangeScaleFit FitRangeScale(const std::vector<AnchorRangeView>& views);

}  // namespace monotag
