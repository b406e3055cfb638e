#pragma once
// Smooth motion from waypoints: cubic Hermite (Catmull-Rom tangents, at rest at both ends)
// for positions and look-at targets, slerp with smoothstep for body rotations, and a
// seeded head-like jitter on the camera.

#include <vector>

#include "monotag/core/rigid3.h"
#include "monotag/synth/scene.h"

namespace monotag::synth {

// Position of a Hermite spline through (times[i], points[i]) at time t (clamped).
Eigen::Vector3d InterpolateSpline(const std::vector<double>& times,
                                  const std::vector<Eigen::Vector3d>& points, double t);

// world_from_camera with OpenCV axes (z towards the target, y down, world z up).
Rigid3d LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target);

class CameraMotion {
 public:
  CameraMotion(const std::vector<CameraWaypoint>& waypoints, const JitterSpec& jitter);
  Rigid3d WorldFromCamera(double t_s) const;

 private:
  std::vector<double> times_;
  std::vector<Eigen::Vector3d> positions_;
  std::vector<Eigen::Vector3d> targets_;
  JitterSpec jitter_;
  double phases_[6][3];
};

class BodyMotion {
 public:
  explicit BodyMotion(const std::vector<BodyWaypoint>& waypoints);
  Rigid3d WorldFromBody(double t_s) const;

 private:
  std::vector<double> times_;
  std::vector<Eigen::Vector3d> positions_;
  std::vector<Eigen::Quaterniond> rotations_;
};

Eigen::Quaterniond QuaternionFromRpyDeg(const Eigen::Vector3d& rpy_deg);

}  // namespace monotag::synth
