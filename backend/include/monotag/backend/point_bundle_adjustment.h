#pragma once
// Bundle adjustment of camera poses and 3-D points with the ORB reprojection residual
// (octave-dependent sigma, Huber loss, Schur solver). Pose-only optimisation is the case of
// one free camera and fixed points; local BA fixes boundary keyframes. Values change; the
// per-observation chi-square is returned so that the tracker decides about outliers.

#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/rigid3.h"

namespace monotag {

struct PointObservation {
  int camera = 0;  // index into camera_from_world
  int point = 0;   // index into points
  Eigen::Vector2d pixel;
  double sigma_px = 1.0;  // 1.2^octave for ORB keypoints
};

struct PointBundleOptions {
  double huber_chi = 2.4477;  // sqrt(5.991): the 95 % chi-square bound for 2 dof
  int max_iterations = 20;
  int num_threads = 1;
};

struct PointBundleSummary {
  bool usable = false;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  std::vector<double> chi2;  // per observation, whitened squared error after the solve
  std::string brief;
};

PointBundleSummary SolvePointBundle(const Camera& camera, std::vector<Rigid3d>* camera_from_world,
                                    std::vector<Eigen::Vector3d>* points, const std::vector<bool>& camera_fixed,
                                    const std::vector<bool>& point_fixed, const std::vector<PointObservation>& observations,
                                    const PointBundleOptions& options);

}  // namespace monotag
