#include "monotag/core/sim3.h"

#include <cmath>

namespace monotag {

Sim3d::Sim3d(double scale, const Eigen::Quaterniond& rotation_in,
             const Eigen::Vector3d& translation_in)
    : rotation(rotation_in.normalized()), translation(translation_in), log_scale(std::log(scale)) {}

double Sim3d::scale() const { return std::exp(log_scale); }

namespace {

// The matrix W of the Sim(3) exponential, t = W * rho (Strasdat's thesis, eq. 6.43),
// written with the rotation vector phi and log-scale sigma.
Eigen::Matrix3d Sim3TranslationJacobian(const Eigen::Vector3d& phi, double sigma) {
  const double theta = phi.norm();
  const Eigen::Matrix3d skew = SkewSymmetric(phi);
  const Eigen::Matrix3d skew2 = skew * skew;
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  constexpr double kEps = 1e-7;
  const double scale = std::exp(sigma);
  double a, b, c;
  if (std::abs(sigma) < kEps) {
    c = 1.0;
    if (theta < kEps) {
      a = 0.5;
      b = 1.0 / 6.0;
    } else {
      const double t2 = theta * theta;
      a = (1.0 - std::cos(theta)) / t2;
      b = (theta - std::sin(theta)) / (t2 * theta);
    }
  } else {
    c = (scale - 1.0) / sigma;
    if (theta < kEps) {
      const double s2 = sigma * sigma;
      a = ((sigma - 1.0) * scale + 1.0) / s2;
      b = (scale * 0.5 * s2 + scale - 1.0 - sigma * scale) / (s2 * sigma);
    } else {
      const double t2 = theta * theta;
      const double st = scale * std::sin(theta);
      const double ct = scale * std::cos(theta);
      const double denom = t2 + sigma * sigma;
      a = (st * sigma + (1.0 - ct) * theta) / (theta * denom);
      b = (c - ((ct - 1.0) * sigma + st * theta) / denom) / t2;
    }
  }
  return a * skew + b * skew2 + c * identity;
}

}  // namespace

Sim3d Sim3d::Exp(const Vector7d& tangent) {
  const Eigen::Vector3d rho = tangent.head<3>();
  const Eigen::Vector3d phi = tangent.segment<3>(3);
  const double sigma = tangent(6);
  Sim3d result;
  result.rotation = QuaternionFromRotationVector(phi);
  result.translation = Sim3TranslationJacobian(phi, sigma) * rho;
  result.log_scale = sigma;
  return result;
}

Vector7d Sim3d::Log() const {
  const Eigen::Vector3d phi = RotationVectorFromQuaternion(rotation);
  Vector7d tangent;
  tangent.head<3>() = Sim3TranslationJacobian(phi, log_scale).inverse() * translation;
  tangent.segment<3>(3) = phi;
  tangent(6) = log_scale;
  return tangent;
}

Sim3d Sim3d::Inverse() const {
  Sim3d inverse;
  inverse.rotation = rotation.conjugate();
  inverse.log_scale = -log_scale;
  inverse.translation = -(inverse.scale() * (inverse.rotation * translation));
  return inverse;
}

Eigen::Matrix4d Sim3d::ToMatrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = scale() * rotation.toRotationMatrix();
  m.block<3, 1>(0, 3) = translation;
  return m;
}

Sim3d Sim3d::operator*(const Sim3d& other) const {
  Sim3d result;
  result.rotation = (rotation * other.rotation).normalized();
  result.translation = scale() * (rotation * other.translation) + translation;
  result.log_scale = log_scale + other.log_scale;
  return result;
}

Rigid3d Sim3d::TransformPose(const Rigid3d& a_from_x) const {
  return Rigid3d(rotation * a_from_x.rotation, (*this) * a_from_x.translation);
}

}  // namespace monotag
