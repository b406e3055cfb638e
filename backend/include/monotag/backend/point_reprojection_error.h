#pragma once
// Residual 2 (pixels, whitened by the keypoint's octave sigma): a map point seen in a frame.
// Parameter blocks: [camera_from_world rotation (Eigen quaternion x y z w, 4),
//                    camera_from_world translation (3), world point (3)].
// Templated on the camera model (camera_models.h); intrinsics are constants.
// CreateWithFixedPoint / CreateWithFixedCamera: the same residual with the point or the
// camera a constant (pose-only solves, the boundary keyframes of local BA).

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

namespace monotag {

template <typename CameraModel>
class PointReprojectionError {
 public:
  PointReprojectionError(const Eigen::Vector2d& observed_px, const double* camera_params, double model_limit,
                         double sigma_px)
      : observed_px_(observed_px), model_limit_(model_limit), sigma_px_(sigma_px) {
    for (int i = 0; i < CameraModel::kNumParams; ++i) camera_params_[i] = camera_params[i];
  }

  template <typename T>
  bool operator()(const T* camera_q, const T* camera_t, const T* point, T* residual) const {
    const T q_wxyz[4] = {camera_q[3], camera_q[0], camera_q[1], camera_q[2]};
    T camera[3];
    ceres::UnitQuaternionRotatePoint(q_wxyz, point, camera);
    for (int i = 0; i < 3; ++i) camera[i] += camera_t[i];
    T params[CameraModel::kNumParams];
    for (int i = 0; i < CameraModel::kNumParams; ++i) params[i] = T(camera_params_[i]);
    T pixel[2];
    bool ok;
    if constexpr (CameraModel::kNumParams == 4) {
      ok = CameraModel::Project(params, camera, pixel);
    } else {
      ok = CameraModel::Project(params, camera, pixel, model_limit_);
    }
    if (!ok) return false;
    residual[0] = (pixel[0] - T(observed_px_.x())) / T(sigma_px_);
    residual[1] = (pixel[1] - T(observed_px_.y())) / T(sigma_px_);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed_px, const double* camera_params,
                                     double model_limit, double sigma_px) {
    return new ceres::AutoDiffCostFunction<PointReprojectionError, 2, 4, 3, 3>(
        new PointReprojectionError(observed_px, camera_params, model_limit, sigma_px));
  }

  // The same residual with the point held constant: blocks [camera q (4), camera t (3)].
  // Pose-only tracking differentiates 7 parameters instead of 10 and the points never
  // become parameter blocks.
  class FixedPoint {
   public:
    FixedPoint(const PointReprojectionError& error, const Eigen::Vector3d& point) : error_(error), point_(point) {}
    template <typename T>
    bool operator()(const T* camera_q, const T* camera_t, T* residual) const {
      const T point[3] = {T(point_.x()), T(point_.y()), T(point_.z())};
      return error_(camera_q, camera_t, point, residual);
    }

   private:
    PointReprojectionError error_;
    Eigen::Vector3d point_;
  };

  // The same residual seen from a constant camera: blocks [world point (3)]. Local BA's
  // boundary keyframes hold the window this way.
  class FixedCamera {
   public:
    FixedCamera(const PointReprojectionError& error, const double* camera_q, const double* camera_t) : error_(error) {
      for (int i = 0; i < 4; ++i) q_[i] = camera_q[i];
      for (int i = 0; i < 3; ++i) t_[i] = camera_t[i];
    }
    template <typename T>
    bool operator()(const T* point, T* residual) const {
      const T q[4] = {T(q_[0]), T(q_[1]), T(q_[2]), T(q_[3])};
      const T t[3] = {T(t_[0]), T(t_[1]), T(t_[2])};
      return error_(q, t, point, residual);
    }

   private:
    PointReprojectionError error_;
    double q_[4];
    double t_[3];
  };

  static ceres::CostFunction* CreateWithFixedCamera(const Eigen::Vector2d& observed_px, const double* camera_params,
                                                    double model_limit, double sigma_px, const double* camera_q,
                                                    const double* camera_t) {
    return new ceres::AutoDiffCostFunction<FixedCamera, 2, 3>(
        new FixedCamera(PointReprojectionError(observed_px, camera_params, model_limit, sigma_px), camera_q, camera_t));
  }

  static ceres::CostFunction* CreateWithFixedPoint(const Eigen::Vector2d& observed_px, const double* camera_params,
                                                   double model_limit, double sigma_px, const Eigen::Vector3d& point) {
    return new ceres::AutoDiffCostFunction<FixedPoint, 2, 4, 3>(
        new FixedPoint(PointReprojectionError(observed_px, camera_params, model_limit, sigma_px), point));
  }

 private:
  Eigen::Vector2d observed_px_;
  double camera_params_[CameraModel::kNumParams];
  double model_limit_;
  double sigma_px_;
};

}  // namespace monotag
