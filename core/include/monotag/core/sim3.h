#pragma once
// Similarity transforms b_from_a: p_b = scale * R * p_a + t.
// Stored as quaternion, translation and log-scale (the parameterisation the Sim(3) scale
// graph optimises); the tangent is [rho, phi, sigma] with sigma = d(log scale).

#include "monotag/core/rigid3.h"

namespace monotag {

using Vector7d = Eigen::Matrix<double, 7, 1>;

struct Sim3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double log_scale = 0.0;

  Sim3d() = default;
  Sim3d(double scale, const Eigen::Quaterniond& rotation_in, const Eigen::Vector3d& translation_in);
  explicit Sim3d(const Rigid3d& rigid)
      : rotation(rigid.rotation), translation(rigid.translation), log_scale(0.0) {}

  static Sim3d Identity() { return Sim3d(); }
  static Sim3d Exp(const Vector7d& tangent);

  double scale() const;
  Vector7d Log() const;
  Sim3d Inverse() const;
  Eigen::Matrix4d ToMatrix() const;
  // Drops the scale: the rigid part of the transform.
  Rigid3d ToRigid() const { return Rigid3d(rotation, translation); }

  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const {
    return scale() * (rotation * point) + translation;
  }
  Sim3d operator*(const Sim3d& other) const;
  // Transforms a rigid pose world_from_x of the source frame into the target frame,
  // keeping it rigid: the translation is scaled, the rotation composed.
  Rigid3d TransformPose(const Rigid3d& a_from_x) const;
};

}  // namespace monotag
