#pragma once
// The ORB point residual of point_reprojection_error.h with hand-written pose and point
// Jacobians: bundle adjustment spends most of its time differentiating this residual, and
// 10-dimensional jets cost about three times the chain rule below. Only the camera
// projection (2x3) is differentiated automatically, on 3-dimensional jets, so every camera
// model works unchanged. The autodiff functor stays the reference the tests compare with.
//
// Blocks as in PointReprojectionError: camera q (Eigen x y z w, 4), camera t (3), point (3);
// kFixedPoint drops the point block (pose-only), kFixedCamera the two camera blocks.

#include <ceres/jet.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <type_traits>

namespace monotag {

enum class PointCostBlocks { kPoseAndPoint, kFixedPoint, kFixedCamera };

namespace internal {

template <PointCostBlocks kBlocks>
struct PointCostBase;
template <>
struct PointCostBase<PointCostBlocks::kPoseAndPoint> {
  using Type = ceres::SizedCostFunction<2, 4, 3, 3>;
};
template <>
struct PointCostBase<PointCostBlocks::kFixedPoint> {
  using Type = ceres::SizedCostFunction<2, 4, 3>;
};
template <>
struct PointCostBase<PointCostBlocks::kFixedCamera> {
  using Type = ceres::SizedCostFunction<2, 3>;
};

// p = X + 2w (v x X) + 2 v x (v x X): ceres::UnitQuaternionRotatePoint, and its
// derivatives apart: a cost evaluation without Jacobians (every trust-region step's trial)
// and the blocks held constant need none of them.
inline Eigen::Matrix3d Skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return m;
}

inline Eigen::Vector3d RotatePoint(const double* q_xyzw, const Eigen::Vector3d& x) {
  const Eigen::Vector3d v(q_xyzw[0], q_xyzw[1], q_xyzw[2]);
  const Eigen::Vector3d vx = v.cross(x);
  return x + 2.0 * q_xyzw[3] * vx + 2.0 * v.cross(vx);
}

// d p / d q, columns x y z w.
inline Eigen::Matrix<double, 3, 4> RotatedPointByQuaternion(const double* q_xyzw, const Eigen::Vector3d& x) {
  const Eigen::Vector3d v(q_xyzw[0], q_xyzw[1], q_xyzw[2]);
  const double w = q_xyzw[3];
  Eigen::Matrix<double, 3, 4> d_q;
  d_q.leftCols<3>() = -2.0 * w * Skew(x) + 2.0 * (v.dot(x) * Eigen::Matrix3d::Identity() + v * x.transpose() -
                                                 2.0 * x * v.transpose());
  d_q.col(3) = 2.0 * v.cross(x);
  return d_q;
}

// d p / d X: the rotation matrix.
inline Eigen::Matrix3d RotatedPointByPoint(const double* q_xyzw) {
  const Eigen::Matrix3d sv = Skew(Eigen::Vector3d(q_xyzw[0], q_xyzw[1], q_xyzw[2]));
  return Eigen::Matrix3d::Identity() + 2.0 * q_xyzw[3] * sv + 2.0 * sv * sv;
}

}  // namespace internal

template <typename CameraModel, PointCostBlocks kBlocks>
class PointReprojectionCost : public internal::PointCostBase<kBlocks>::Type {
 public:
  // `camera_q`, `camera_t`: the constant camera (kFixedCamera); `point`: the constant point
  // (kFixedPoint). Unused otherwise.
  PointReprojectionCost(const Eigen::Vector2d& observed_px, const double* camera_params, double model_limit,
                        double sigma_px, const double* camera_q = nullptr, const double* camera_t = nullptr,
                        const Eigen::Vector3d& point = Eigen::Vector3d::Zero())
      : observed_px_(observed_px), model_limit_(model_limit), inverse_sigma_(1.0 / sigma_px), point_(point) {
    for (int i = 0; i < CameraModel::kNumParams; ++i) camera_params_[i] = camera_params[i];
    for (int i = 0; i < 4; ++i) q_[i] = camera_q ? camera_q[i] : 0.0;
    for (int i = 0; i < 3; ++i) t_[i] = camera_t ? camera_t[i] : 0.0;
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* q = q_;
    const double* t = t_;
    Eigen::Vector3d x = point_;
    if constexpr (kBlocks == PointCostBlocks::kFixedCamera) {
      x = Eigen::Map<const Eigen::Vector3d>(parameters[0]);
    } else {
      q = parameters[0];
      t = parameters[1];
      if constexpr (kBlocks == PointCostBlocks::kPoseAndPoint) x = Eigen::Map<const Eigen::Vector3d>(parameters[2]);
    }
    const Eigen::Vector3d camera = internal::RotatePoint(q, x) + Eigen::Vector3d(t[0], t[1], t[2]);

    if (!jacobians) {  // the cost alone: no jets
      const double point[3] = {camera.x(), camera.y(), camera.z()};
      double pixel[2];
      if (!Project(point, pixel)) return false;
      residuals[0] = (pixel[0] - observed_px_.x()) * inverse_sigma_;
      residuals[1] = (pixel[1] - observed_px_.y()) * inverse_sigma_;
      return true;
    }
    using Jet = ceres::Jet<double, 3>;
    const Jet point[3] = {Jet(camera.x(), 0), Jet(camera.y(), 1), Jet(camera.z(), 2)};
    Jet pixel[2];
    if (!Project(point, pixel)) return false;
    residuals[0] = (pixel[0].a - observed_px_.x()) * inverse_sigma_;
    residuals[1] = (pixel[1].a - observed_px_.y()) * inverse_sigma_;

    Eigen::Matrix<double, 2, 3> d_camera;  // whitened residual by camera-frame point
    d_camera.row(0) = pixel[0].v.transpose() * inverse_sigma_;
    d_camera.row(1) = pixel[1].v.transpose() * inverse_sigma_;
    const auto write = [&](int block, const auto& value) {
      if (!jacobians[block]) return;
      using Block = Eigen::Matrix<double, 2, std::decay_t<decltype(value)>::ColsAtCompileTime, Eigen::RowMajor>;
      Eigen::Map<Block> jacobian(jacobians[block]);
      jacobian = value;
    };
    if constexpr (kBlocks == PointCostBlocks::kFixedCamera) {
      write(0, (d_camera * internal::RotatedPointByPoint(q)).eval());
    } else {
      if (jacobians[0]) write(0, (d_camera * internal::RotatedPointByQuaternion(q, x)).eval());
      write(1, d_camera);
      if constexpr (kBlocks == PointCostBlocks::kPoseAndPoint)
        if (jacobians[2]) write(2, (d_camera * internal::RotatedPointByPoint(q)).eval());
    }
    return true;
  }

 private:
  template <typename T>
  bool Project(const T* camera_point, T* pixel) const {
    T params[CameraModel::kNumParams];
    for (int i = 0; i < CameraModel::kNumParams; ++i) params[i] = T(camera_params_[i]);
    if constexpr (CameraModel::kNumParams == 4) {
      return CameraModel::Project(params, camera_point, pixel);
    } else {
      return CameraModel::Project(params, camera_point, pixel, model_limit_);
    }
  }

  Eigen::Vector2d observed_px_;
  double camera_params_[CameraModel::kNumParams];
  double model_limit_;
  double inverse_sigma_;
  double q_[4];
  double t_[3];
  Eigen::Vector3d point_;
};

}  // namespace monotag
