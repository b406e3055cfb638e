#include "monotag/core/rigid3.h"

#include <cmath>

namespace monotag {
namespace {
constexpr double kSmallAngle = 1e-10;
}  // namespace

Eigen::Matrix3d SkewSymmetric(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  if (angle < kSmallAngle) {
    // First-order expansion keeps tiny rotations exact to machine precision.
    Eigen::Quaterniond q(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z());
    return q.normalized();
  }
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, phi / angle));
}

Eigen::Vector3d RotationVectorFromQuaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // shortest rotation, angle in [0, pi]
  const double sin_half = q.vec().norm();
  if (sin_half < kSmallAngle) return 2.0 * q.vec();
  const double angle = 2.0 * std::atan2(sin_half, q.w());
  return q.vec() * (angle / sin_half);
}

Eigen::Matrix3d SO3LeftJacobian(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  const Eigen::Matrix3d skew = SkewSymmetric(phi);
  if (angle < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * skew + skew * skew / 6.0;
  const double a2 = angle * angle;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(angle)) / a2 * skew +
         (angle - std::sin(angle)) / (a2 * angle) * skew * skew;
}

double RotationAngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return RotationVectorFromQuaternion(a.conjugate() * b).norm();
}

Rigid3d Rigid3d::FromMatrix(const Eigen::Matrix4d& matrix) {
  return Rigid3d(Eigen::Quaterniond(Eigen::Matrix3d(matrix.block<3, 3>(0, 0))),
                 matrix.block<3, 1>(0, 3));
}

Rigid3d Rigid3d::Exp(const Vector6d& tangent) {
  const Eigen::Vector3d rho = tangent.head<3>();
  const Eigen::Vector3d phi = tangent.tail<3>();
  return Rigid3d(QuaternionFromRotationVector(phi), SO3LeftJacobian(phi) * rho);
}

Vector6d Rigid3d::Log() const {
  const Eigen::Vector3d phi = RotationVectorFromQuaternion(rotation);
  Vector6d tangent;
  tangent.head<3>() = SO3LeftJacobian(phi).inverse() * translation;
  tangent.tail<3>() = phi;
  return tangent;
}

Rigid3d Rigid3d::Inverse() const {
  const Eigen::Quaterniond inverse_rotation = rotation.conjugate();
  return Rigid3d(inverse_rotation, -(inverse_rotation * translation));
}

Eigen::Matrix4d Rigid3d::ToMatrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 4>(0, 0) = ToMatrix3x4();
  return m;
}

Eigen::Matrix<double, 3, 4> Rigid3d::ToMatrix3x4() const {
  Eigen::Matrix<double, 3, 4> m;
  m.block<3, 3>(0, 0) = rotation.toRotationMatrix();
  m.col(3) = translation;
  return m;
}

}  // namespace monotag
