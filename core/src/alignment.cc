#include "monotag/core/alignment.h"

#include <Eigen/SVD>

#include "monotag/core/errors.h"

namespace monotag {

std::optional<Sim3d> AlignUmeyama(const std::vector<Eigen::Vector3d>& source,
                                  const std::vector<Eigen::Vector3d>& target,
                                  bool estimate_scale) {
  MONOTAG_CHECK(source.size() == target.size(), "AlignUmeyama: point sets differ in size");
  const size_t n = source.size();
  if (n < 3) return std::nullopt;

  Eigen::Vector3d mean_source = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_target = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    mean_source += source[i];
    mean_target += target[i];
  }
  mean_source /= static_cast<double>(n);
  mean_target /= static_cast<double>(n);

  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double source_variance = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d s = source[i] - mean_source;
    covariance += (target[i] - mean_target) * s.transpose();
    source_variance += s.squaredNorm();
  }
  covariance /= static_cast<double>(n);
  source_variance /= static_cast<double>(n);
  if (source_variance <= 1e-18) return std::nullopt;

  Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d singular = svd.singularValues();
  // Rotation is unobservable when the points are (nearly) collinear.
  if (singular(1) <= 1e-12 * std::max(1.0, singular(0))) return std::nullopt;

  Eigen::Matrix3d sign = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) sign(2, 2) = -1.0;
  const Eigen::Matrix3d rotation = svd.matrixU() * sign * svd.matrixV().transpose();
  const double scale =
      estimate_scale ? (singular.asDiagonal() * sign).trace() / source_variance : 1.0;
  const Eigen::Vector3d translation = mean_target - scale * rotation * mean_source;
  return Sim3d(scale, Eigen::Quaterniond(rotation), translation);
}

}  // namespace monotag
