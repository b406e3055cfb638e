#pragma once
// One factor graph over camera poses, ORB map points and static marker poses: the ORB
// reprojection residual (octave sigma, Huber) and the marker-corner residual (sides fixed,
// so the markers carry the metric scale). Pose-only tracking, local and global BA of a
// metric map are instances with different blocks held fixed. Values change; per-observation
// errors are returned so that the tracker decides about outliers.

#include <string>
#include <vector>

#include "monotag/backend/marker_bundle_adjustment.h"
#include "monotag/backend/point_bundle_adjustment.h"

namespace monotag {

struct JointBundleProblem {
  std::vector<Rigid3d> camera_from_world;
  std::vector<bool> camera_fixed;
  std::vector<Eigen::Vector3d> points;
  std::vector<bool> point_fixed;
  std::vector<Rigid3d> world_from_marker;
  std::vector<double> side_m;
  std::vector<bool> marker_fixed;
  std::vector<PointObservation> point_observations;
  std::vector<MarkerCornerObservation> marker_observations;
};

struct JointBundleOptions {
  PointBundleOptions points;
  MarkerBundleOptions markers;  // corner sigma and Huber threshold; iterations come from points
};

struct JointBundleSummary {
  bool usable = false;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  std::vector<double> point_chi2;       // per point observation, after the solve
  std::vector<double> marker_rms_px;    // per marker observation, after the solve
  std::string brief;
};

JointBundleSummary SolveJointBundle(const Camera& camera, JointBundleProblem* problem, const JointBundleOptions& options);

}  // namespace monotag
