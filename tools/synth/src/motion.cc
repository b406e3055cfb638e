#include "monotag/synth/motion.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "monotag/core/angles.h"
#include "monotag/core/errors.h"

namespace monotag::synth {
namespace {


// Index i of the segment [times[i], times[i+1]] holding t, and the local parameter in [0,1].
std::pair<size_t, double> Locate(const std::vector<double>& times, double t) {
  if (times.size() == 1 || t <= times.front()) return {0, 0.0};
  if (t >= times.back()) return {times.size() - 2, 1.0};
  const size_t i = std::upper_bound(times.begin(), times.end(), t) - times.begin() - 1;
  return {i, (t - times[i]) / (times[i + 1] - times[i])};
}

}  // namespace

Eigen::Vector3d InterpolateSpline(const std::vector<double>& times,
                                  const std::vector<Eigen::Vector3d>& points, double t) {
  MONOTAG_CHECK(!times.empty() && times.size() == points.size(), "spline needs points");
  if (times.size() == 1) return points[0];
  const auto [i, s] = Locate(times, t);
  const auto tangent = [&](size_t k) -> Eigen::Vector3d {
    if (k == 0 || k + 1 == points.size()) return Eigen::Vector3d::Zero();  // at rest at the ends
    return (points[k + 1] - points[k - 1]) / (times[k + 1] - times[k - 1]);
  };
  const double dt = times[i + 1] - times[i];
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * points[i] + (s3 - 2 * s2 + s) * dt * tangent(i) +
         (-2 * s3 + 3 * s2) * points[i + 1] + (s3 - s2) * dt * tangent(i + 1);
}

Rigid3d LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - position).normalized();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  if (std::abs(z.dot(up)) > 0.999) up = Eigen::Vector3d::UnitY();  // looking straight down
  const Eigen::Vector3d x = z.cross(up).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d rotation;
  rotation << x, y, z;
  return Rigid3d(Eigen::Quaterniond(rotation), position);
}

Eigen::Quaterniond QuaternionFromRpyDeg(const Eigen::Vector3d& rpy_deg) {
  const Eigen::Vector3d r = rpy_deg * kPi / 180.0;
  return Eigen::Quaterniond(Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()));
}

CameraMotion::CameraMotion(const std::vector<CameraWaypoint>& waypoints, const JitterSpec& jitter)
    : jitter_(jitter) {
  for (const CameraWaypoint& w : waypoints) {
    times_.push_back(w.t_s);
    positions_.push_back(w.position_m);
    targets_.push_back(w.look_at_m);
  }
  std::mt19937 rng(jitter.seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * kPi);
  for (auto& axis : phases_)
    for (double& p : axis) p = phase(rng);
}

Rigid3d CameraMotion::WorldFromCamera(double t_s) const {
  const Rigid3d look = LookAt(InterpolateSpline(times_, positions_, t_s),
                              InterpolateSpline(times_, targets_, t_s));
  // Three incommensurate frequencies per axis; the amplitude is the per-axis RMS.
  static constexpr double kRotationHz[3] = {0.31, 0.87, 1.93};
  static constexpr double kTranslationHz[3] = {0.53, 1.27, 2.21};
  const double norm = std::sqrt(2.0 / 3.0);  // RMS of a sum of three unit sinusoids is sqrt(1.5)
  Eigen::Vector3d phi, rho;
  for (int axis = 0; axis < 3; ++axis) {
    double r = 0.0, p = 0.0;
    for (int k = 0; k < 3; ++k) {
      r += std::sin(2 * kPi * kRotationHz[k] * t_s + phases_[axis][k]);
      p += std::sin(2 * kPi * kTranslationHz[k] * t_s + phases_[axis + 3][k]);
    }
    phi[axis] = r * norm * jitter_.rotation_deg * kPi / 180.0;
    rho[axis] = p * norm * jitter_.translation_m;
  }
  // Jitter acts in the camera frame, as a head nodding around the eye.
  return Rigid3d(look.rotation * QuaternionFromRotationVector(phi), look.translation + look.rotation * rho);
}

BodyMotion::BodyMotion(const std::vector<BodyWaypoint>& waypoints) {
  for (const BodyWaypoint& w : waypoints) {
    times_.push_back(w.t_s);
    positions_.push_back(w.position_m);
    rotations_.push_back(QuaternionFromRpyDeg(w.rpy_deg));
  }
}

Rigid3d BodyMotion::WorldFromBody(double t_s) const {
  const Eigen::Vector3d position = InterpolateSpline(times_, positions_, t_s);
  if (rotations_.size() == 1) return Rigid3d(rotations_[0], position);
  const auto [i, s] = Locate(times_, t_s);
  const double smooth = s * s * (3.0 - 2.0 * s);
  return Rigid3d(rotations_[i].slerp(smooth, rotations_[i + 1]), position);
}

}  // namespace monotag::synth
