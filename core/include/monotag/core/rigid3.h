#pragma once
// Rigid transforms. Naming: `b_from_a` maps points expressed in frame a into frame b,
// so `cam_from_world * world_from_marker` is `cam_from_marker`.
//
// Quaternion convention (the one place it is written down):
//  - Hamilton quaternions, Eigen storage (x, y, z, w) in memory and in Ceres parameter blocks.
//  - JSON exports write `q_wxyz` = [w, x, y, z]; TUM files write `qx qy qz qw`.
//  - Quaternions are kept unit-norm with w >= 0 in exports (q and -q are the same rotation).
//  - Tangent vectors are [rho (translation part), phi (rotation vector)], phi in radians.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace monotag {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Rotation vector (axis * angle, radians) <-> rotation.
Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& phi);
Eigen::Vector3d RotationVectorFromQuaternion(const Eigen::Quaterniond& q);
// Left Jacobian of SO(3) and its inverse, used by the SE(3)/Sim(3) exponentials.
Eigen::Matrix3d SO3LeftJacobian(const Eigen::Vector3d& phi);
Eigen::Matrix3d SkewSymmetric(const Eigen::Vector3d& v);
// Angle in radians between two rotations.
double RotationAngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Quaterniond& rotation_in, const Eigen::Vector3d& translation_in)
      : rotation(rotation_in.normalized()), translation(translation_in) {}

  static Rigid3d Identity() { return Rigid3d(); }
  static Rigid3d FromMatrix(const Eigen::Matrix4d& matrix);
  // SE(3) exponential of the tangent [rho, phi].
  static Rigid3d Exp(const Vector6d& tangent);

  Vector6d Log() const;
  Rigid3d Inverse() const;
  Eigen::Matrix4d ToMatrix() const;
  Eigen::Matrix<double, 3, 4> ToMatrix3x4() const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const {
    return rotation * point + translation;
  }
  Rigid3d operator*(const Rigid3d& other) const {
    return Rigid3d(rotation * other.rotation, rotation * other.translation + translation);
  }
};

}  // namespace monotag
