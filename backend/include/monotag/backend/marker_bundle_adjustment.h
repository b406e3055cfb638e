#pragma once
// Bundle adjustment over camera poses and static marker poses with the marker-corner
// residual (marker sides fixed: they carry the metric scale). With every marker fixed and
// one camera it is the joint PnP refinement of a frame. Changes values only; returns the
// per-observation residuals so that the caller (the tracker) decides about outliers.

#include <array>
#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/rigid3.h"

namespace monotag {

struct MarkerCornerObservation {
  int camera = 0;  // index into camera_from_world
  int marker = 0;  // index into world_from_marker / side_m: a marker, or a rigid board
  std::array<Eigen::Vector2d, 4> corners_px;
  double weight = 1.0;  // scales the residual (assist-only evidence uses 0.05)
  // For a member of a rigid board whose pose is the parameter: the member's pose in the
  // board frame and its side (0: the slot's own side_m, for a plain marker).
  Rigid3d slot_from_marker;
  double member_side_m = 0.0;
};

struct MarkerBundleOptions {
  double sigma_px = 0.5;   // corner noise: residuals are in units of sigma
  double huber_px = 2.0;   // robust loss threshold, in pixels
  int max_iterations = 50;
  int num_threads = 1;
};

struct MarkerBundleSummary {
  bool usable = false;  // the solver reported a usable solution
  int iterations = 0;
  double initial_rms_px = 0.0;
  double final_rms_px = 0.0;
  std::vector<double> observation_rms_px;  // per observation, after the solve
  std::string brief;                       // Ceres' one-line report
};

MarkerBundleSummary SolveMarkerBundle(const Camera& camera, std::vector<Rigid3d>* camera_from_world,
                                      std::vector<Rigid3d>* world_from_marker, const std::vector<double>& side_m,
                                      const std::vector<bool>& camera_fixed, const std::vector<bool>& marker_fixed,
                                      const std::vector<MarkerCornerObservation>& observations,
                                      const MarkerBundleOptions& options);

// The four corners of a marker of side `side_m` in its own frame, in the canonical order.
std::array<Eigen::Vector3d, 4> MarkerCornersInMarker(double side_m);

// Corner reprojection RMS of one observation for given poses (infinity if not projectable).
double MarkerObservationRms(const Camera& camera, const Rigid3d& camera_from_world, const Rigid3d& world_from_marker,
                            double side_m, const std::array<Eigen::Vector2d, 4>& corners_px);

// The four corners of an observation in its slot's frame.
std::array<Eigen::Vector3d, 4> ObservedCornersInSlot(const MarkerCornerObservation& observation, double slot_side_m);

}  // namespace monotag
