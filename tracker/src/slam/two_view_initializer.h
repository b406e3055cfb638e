#pragma once
// Monocular initialisation from two views (docs/method.md): essential-matrix and homography
// hypotheses by RANSAC on undistorted bearings (so every camera model works), model
// selection by inlier support, pose recovery, triangulation with positive-depth, parallax
// and reprojection checks. It refuses — with a reason — when the geometry is
// under-constrained: too few points or too little parallax (a stationary camera gets no
// pose). The translation has unit norm: the scale is arbitrary until markers fix it.

#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/rigid3.h"
#include "monotag/tracker/tracker_options.h"

namespace monotag {

struct TwoViewResult {
  bool success = false;
  std::string reason;              // "ok", or why it refused
  std::string model;               // "essential" or "homography"
  Rigid3d second_from_first;       // |t| = 1
  std::vector<Eigen::Vector3d> points;  // in the first camera's frame, one per input pair
  std::vector<bool> triangulated;       // which pairs gave a good point
  int num_points = 0;
  double parallax_deg = 0.0;  // of the min_points-th best point
};

// `first` and `second` are matched pixel positions (same size).
TwoViewResult InitializeTwoView(const Camera& camera, const std::vector<Eigen::Vector2d>& first,
                                const std::vector<Eigen::Vector2d>& second, const TwoViewOptions& options);

}  // namespace monotag
